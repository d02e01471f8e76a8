//! Bakes the golden vectors (protocol/golden/vectors.json) into the image as byte tables, and puts
//! memory.x where the linker finds it.

use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    std::fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");

    let golden = "../../../protocol/golden/vectors.json";
    println!("cargo:rerun-if-changed={golden}");
    let text = std::fs::read_to_string(golden).expect("protocol/golden/vectors.json");
    let json: serde_json::Value = serde_json::from_str(&text).expect("golden vectors are JSON");
    let mut src = String::from(
        "/// (name, payload, frames as (29-bit id, data)) from protocol/golden/vectors.json.\n",
    );
    src.push_str("pub const EXPECTED: &[(&str, &[u8], &[(u32, &[u8])])] = &[\n");
    let hex = |s: &str| -> String {
        (0..s.len())
            .step_by(2)
            .map(|i| format!("0x{},", &s[i..i + 2]))
            .collect::<String>()
    };
    for v in json["vectors"].as_array().expect("vectors") {
        let name = v["name"].as_str().unwrap();
        let payload = hex(v["payload"].as_str().unwrap());
        let mut frames = String::new();
        for f in v["frames"].as_array().unwrap() {
            let id = u32::from_str_radix(f["id"].as_str().unwrap(), 16).unwrap();
            write!(
                frames,
                "(0x{id:08X}, &[{}]),",
                hex(f["data"].as_str().unwrap())
            )
            .unwrap();
        }
        writeln!(src, "    ({name:?}, &[{payload}], &[{frames}]),").unwrap();
    }
    src.push_str("];\n");
    std::fs::write(out.join("golden_expected.rs"), src).unwrap();
}
