//! PCD (Point Cloud Library format, version 0.7) clouds, read and written with `pcd-rs`.
//!
//! Read: fields `x y z` (F32 or F64) and colour as PCL's packed `rgb`/`rgba` (F32 or U32 holding
//! 0x00RRGGBB) or as separate `r g b` U8 fields; ASCII, binary and binary_compressed data. Written: binary,
//! `x y z` F32 and packed `rgb` F32 when the cloud has colours (what PCL's viewers show in colour).

use std::path::Path;

use nalgebra::Point3;
use pcd_rs::{DataKind, DynReader, DynRecord, DynWriter, Field, Schema, ValueKind, WriterInit};

use super::{format_err, io_err, CloudError, PointCloud};

fn field_f64(field: &Field) -> Option<f64> {
    match field {
        Field::F32(v) if v.len() == 1 => Some(f64::from(v[0])),
        Field::F64(v) if v.len() == 1 => Some(v[0]),
        _ => None,
    }
}

fn packed_rgb(field: &Field) -> Option<[u8; 3]> {
    let bits = match field {
        Field::F32(v) if v.len() == 1 => v[0].to_bits(),
        Field::U32(v) if v.len() == 1 => v[0],
        _ => return None,
    };
    Some([(bits >> 16) as u8, (bits >> 8) as u8, bits as u8])
}

fn field_u8(field: &Field) -> Option<u8> {
    match field {
        Field::U8(v) if v.len() == 1 => Some(v[0]),
        _ => None,
    }
}

enum ColorLayout {
    None,
    Packed(usize),
    Separate([usize; 3]),
}

/// Reads a PCD file (see the module doc for the fields it takes).
pub fn read_pcd(path: &Path) -> Result<PointCloud, CloudError> {
    let reader =
        DynReader::open(path).map_err(|e| format_err(path, format!("not a readable PCD ({e})")))?;
    let names: Vec<String> = reader
        .meta()
        .field_defs
        .iter()
        .map(|f| f.name.to_ascii_lowercase())
        .collect();
    let find = |n: &str| names.iter().position(|x| x == n);
    let [ix, iy, iz] = ["x", "y", "z"].map(&find);
    let (Some(ix), Some(iy), Some(iz)) = (ix, iy, iz) else {
        return Err(format_err(
            path,
            format!("PCD fields are {names:?}; expected x, y and z"),
        ));
    };
    let layout = match (
        find("rgb").or_else(|| find("rgba")),
        find("r"),
        find("g"),
        find("b"),
    ) {
        (Some(i), ..) => ColorLayout::Packed(i),
        (None, Some(r), Some(g), Some(b)) => ColorLayout::Separate([r, g, b]),
        _ => ColorLayout::None,
    };
    let mut cloud = PointCloud::default();
    let mut colors = Vec::new();
    for (i, record) in reader.enumerate() {
        let DynRecord(fields) = record.map_err(|e| format_err(path, format!("point {i}: {e}")))?;
        let coord = |k: usize, axis: &str| {
            fields
                .get(k)
                .and_then(field_f64)
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format_err(
                        path,
                        format!("point {i}: `{axis}` is not a finite F32/F64 number"),
                    )
                })
        };
        cloud.points_m.push(Point3::new(
            coord(ix, "x")?,
            coord(iy, "y")?,
            coord(iz, "z")?,
        ));
        let color = match layout {
            ColorLayout::None => None,
            ColorLayout::Packed(k) => Some(fields.get(k).and_then(packed_rgb)),
            ColorLayout::Separate(ks) => Some((|| {
                Some([
                    field_u8(fields.get(ks[0])?)?,
                    field_u8(fields.get(ks[1])?)?,
                    field_u8(fields.get(ks[2])?)?,
                ])
            })()),
        };
        if let Some(c) = color {
            colors.push(c.ok_or_else(|| {
                format_err(
                    path,
                    format!("point {i}: colour field is not packed rgb or U8 r g b"),
                )
            })?);
        }
    }
    if !matches!(layout, ColorLayout::None) {
        cloud.colors = Some(colors);
    }
    Ok(cloud)
}

/// Writes a binary PCD (x y z as F32; packed rgb as F32 when the cloud has colours).
pub fn write_pcd(path: &Path, cloud: &PointCloud) -> Result<(), CloudError> {
    let mut schema = vec![
        ("x", ValueKind::F32, 1),
        ("y", ValueKind::F32, 1),
        ("z", ValueKind::F32, 1),
    ];
    if cloud.colors.is_some() {
        schema.push(("rgb", ValueKind::F32, 1));
    }
    let mut writer: DynWriter<_> = WriterInit {
        width: cloud.points_m.len() as u64,
        height: 1,
        viewpoint: Default::default(),
        data_kind: DataKind::Binary,
        schema: Some(Schema::from_iter(schema)),
        version: None,
    }
    .create(path)
    .map_err(|e| io_err(path, e))?;
    for (i, p) in cloud.points_m.iter().enumerate() {
        let mut fields = vec![
            Field::F32(vec![p.x as f32]),
            Field::F32(vec![p.y as f32]),
            Field::F32(vec![p.z as f32]),
        ];
        if let Some(colors) = &cloud.colors {
            let c = colors.get(i).copied().unwrap_or([0; 3]);
            let bits = (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]);
            fields.push(Field::F32(vec![f32::from_bits(bits)]));
        }
        writer
            .push(&DynRecord(fields))
            .map_err(|e| io_err(path, e))?;
    }
    writer.finish().map_err(|e| io_err(path, e))
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{sample_cloud, tmp};
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn pcd_round_trips_with_colors() {
        let cloud = sample_cloud(64);
        let path = tmp("round.pcd");
        write_pcd(&path, &cloud).unwrap();
        let back = read_pcd(&path).unwrap();
        assert_eq!(back.colors, cloud.colors);
        for (a, b) in back.points_m.iter().zip(&cloud.points_m) {
            assert_relative_eq!(a, b, epsilon = 1e-6);
        }
        let plain = PointCloud {
            colors: None,
            ..cloud
        };
        write_pcd(&path, &plain).unwrap();
        assert!(read_pcd(&path).unwrap().colors.is_none());
    }

    #[test]
    fn ascii_pcd_with_separate_rgb_reads() {
        let text = "VERSION 0.7\nFIELDS x y z r g b\nSIZE 4 4 4 1 1 1\nTYPE F F F U U U\nCOUNT 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n0.1 0.2 1.5 255 36 0\n-0.1 0 2 10 20 30\n";
        let path = tmp("sep.pcd");
        std::fs::write(&path, text).unwrap();
        let cloud = read_pcd(&path).unwrap();
        assert_eq!(cloud.colors.unwrap(), vec![[255, 36, 0], [10, 20, 30]]);
        assert_relative_eq!(
            cloud.points_m[0],
            Point3::new(0.1, 0.2, 1.5),
            epsilon = 1e-6
        );
    }

    #[test]
    fn corrupt_pcd_is_named() {
        let path = tmp("bad.pcd");
        std::fs::write(&path, "VERSION 0.7\nFIELDS a b\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2\n").unwrap();
        let msg = read_pcd(&path).unwrap_err().to_string();
        assert!(
            msg.contains("bad.pcd") && msg.contains("expected x, y and z"),
            "{msg}"
        );
        std::fs::write(&path, "garbage").unwrap();
        assert!(read_pcd(&path)
            .unwrap_err()
            .to_string()
            .contains("not a readable PCD"));
        let truncated = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n1 2 3\n";
        std::fs::write(&path, truncated).unwrap();
        assert!(read_pcd(&path).is_err());
    }
}
