//! PLY point clouds and triangle meshes (ASCII and binary, read with `ply-rs`).
//!
//! Read: element `vertex` with `x y z` (float or double) and optional `red green blue` (uchar), and an
//! optional element `face` with a `vertex_indices` (or `vertex_index`) list of 3 indices. Written: ASCII,
//! `x y z` as double, colours when present, triangles when given.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::Path;

use nalgebra::Point3;
use ply_rs::parser::Parser;
use ply_rs::ply::{
    Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyDef, PropertyType,
    ScalarType,
};
use ply_rs::writer::Writer;

use super::{format_err, io_err, CloudError, PointCloud};

fn scalar(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => f64::from(v),
        Property::UChar(v) => f64::from(v),
        Property::Short(v) => f64::from(v),
        Property::UShort(v) => f64::from(v),
        Property::Int(v) => f64::from(v),
        Property::UInt(v) => f64::from(v),
        Property::Float(v) => f64::from(v),
        Property::Double(v) => v,
        _ => return None,
    })
}

fn index_list(p: &Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&i| i64::from(i)).collect(),
        Property::ListUChar(v) => v.iter().map(|&i| i64::from(i)).collect(),
        Property::ListShort(v) => v.iter().map(|&i| i64::from(i)).collect(),
        Property::ListUShort(v) => v.iter().map(|&i| i64::from(i)).collect(),
        Property::ListInt(v) => v.iter().map(|&i| i64::from(i)).collect(),
        Property::ListUInt(v) => v.iter().map(|&i| i64::from(i)).collect(),
        _ => return None,
    })
}

/// Reads a PLY file: its vertices (metres, with colours when the file has `red green blue`) and its
/// triangles (empty when the file has no `face` element).
pub fn read_ply(path: &Path) -> Result<(PointCloud, Vec<[u32; 3]>), CloudError> {
    let file = File::open(path).map_err(|e| io_err(path, e))?;
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut BufReader::new(file))
        .map_err(|e| format_err(path, format!("not a readable PLY ({e})")))?;
    let vertices = ply
        .payload
        .get("vertex")
        .ok_or_else(|| format_err(path, "no `vertex` element"))?;
    let vertex_def = &ply.header.elements["vertex"];
    for axis in ["x", "y", "z"] {
        if !vertex_def.properties.contains_key(axis) {
            return Err(format_err(
                path,
                format!("vertex element has no `{axis}` property"),
            ));
        }
    }
    let has_color = ["red", "green", "blue"]
        .iter()
        .all(|c| vertex_def.properties.contains_key(*c));
    let mut points_m = Vec::with_capacity(vertices.len());
    let mut colors = Vec::with_capacity(if has_color { vertices.len() } else { 0 });
    for (i, v) in vertices.iter().enumerate() {
        let get = |name: &str| {
            v.get(name).and_then(scalar).ok_or_else(|| {
                format_err(
                    path,
                    format!("vertex {i}: `{name}` missing or not a number"),
                )
            })
        };
        let p = Point3::new(get("x")?, get("y")?, get("z")?);
        if !p.coords.iter().all(|c| c.is_finite()) {
            return Err(format_err(
                path,
                format!("vertex {i} has a non-finite coordinate"),
            ));
        }
        points_m.push(p);
        if has_color {
            let c = |name: &str| -> Result<u8, CloudError> {
                let x = get(name)?;
                if (0.0..=255.0).contains(&x) {
                    Ok(x as u8)
                } else {
                    Err(format_err(
                        path,
                        format!("vertex {i}: `{name}` = {x} is outside 0..=255"),
                    ))
                }
            };
            colors.push([c("red")?, c("green")?, c("blue")?]);
        }
    }
    let mut faces = Vec::new();
    if let Some(face_elems) = ply.payload.get("face") {
        for (i, f) in face_elems.iter().enumerate() {
            let idx = f
                .get("vertex_indices")
                .or_else(|| f.get("vertex_index"))
                .and_then(index_list)
                .ok_or_else(|| {
                    format_err(
                        path,
                        format!("face {i} has no integer `vertex_indices` list"),
                    )
                })?;
            let ok = idx.len() == 3 && idx.iter().all(|&k| k >= 0 && (k as usize) < points_m.len());
            if !ok {
                return Err(format_err(
                    path,
                    format!(
                        "face {i} is {idx:?}: expected 3 indices below the vertex count {}",
                        points_m.len()
                    ),
                ));
            }
            faces.push([idx[0] as u32, idx[1] as u32, idx[2] as u32]);
        }
    }
    Ok((
        PointCloud {
            points_m,
            colors: has_color.then_some(colors),
        },
        faces,
    ))
}

/// Writes an ASCII PLY: vertices (with colours when the cloud has them) and the given triangles.
pub fn write_ply(
    path: &Path,
    cloud: &PointCloud,
    triangles: &[[u32; 3]],
) -> Result<(), CloudError> {
    let mut ply = Ply::<DefaultElement>::new();
    ply.header.encoding = Encoding::Ascii;
    ply.header.comments.push("belt-vision: metres".into());
    let mut vertex_def = ElementDef::new("vertex".into());
    for axis in ["x", "y", "z"] {
        vertex_def.properties.add(PropertyDef::new(
            axis.into(),
            PropertyType::Scalar(ScalarType::Double),
        ));
    }
    if cloud.colors.is_some() {
        for c in ["red", "green", "blue"] {
            vertex_def.properties.add(PropertyDef::new(
                c.into(),
                PropertyType::Scalar(ScalarType::UChar),
            ));
        }
    }
    ply.header.elements.add(vertex_def);
    let vertices = cloud
        .points_m
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let mut e = DefaultElement::new();
            e.insert("x".into(), Property::Double(p.x));
            e.insert("y".into(), Property::Double(p.y));
            e.insert("z".into(), Property::Double(p.z));
            if let Some(colors) = &cloud.colors {
                let c = colors.get(i).copied().unwrap_or([0; 3]);
                e.insert("red".into(), Property::UChar(c[0]));
                e.insert("green".into(), Property::UChar(c[1]));
                e.insert("blue".into(), Property::UChar(c[2]));
            }
            e
        })
        .collect();
    ply.payload.insert("vertex".into(), vertices);
    if !triangles.is_empty() {
        let mut face_def = ElementDef::new("face".into());
        face_def.properties.add(PropertyDef::new(
            "vertex_indices".into(),
            PropertyType::List(ScalarType::UChar, ScalarType::UInt),
        ));
        ply.header.elements.add(face_def);
        let faces = triangles
            .iter()
            .map(|t| {
                let mut e = DefaultElement::new();
                e.insert("vertex_indices".into(), Property::ListUInt(t.to_vec()));
                e
            })
            .collect();
        ply.payload.insert("face".into(), faces);
    }
    let file = File::create(path).map_err(|e| io_err(path, e))?;
    Writer::new()
        .write_ply(&mut BufWriter::new(file), &mut ply)
        .map_err(|e| io_err(path, e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{sample_cloud, tmp};
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn ply_round_trips_with_colors_and_faces() {
        let cloud = sample_cloud(50);
        let tris = vec![[0, 1, 2], [3, 4, 49]];
        let path = tmp("round.ply");
        write_ply(&path, &cloud, &tris).unwrap();
        let (back, back_tris) = read_ply(&path).unwrap();
        assert_eq!(back.colors, cloud.colors);
        assert_eq!(back_tris, tris);
        for (a, b) in back.points_m.iter().zip(&cloud.points_m) {
            assert_relative_eq!(a, b, epsilon = 1e-12);
        }
    }

    #[test]
    fn binary_ply_from_another_tool_reads() {
        // binary_little_endian, float xyz, no colour: what Open3D and PCL write by default.
        let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n".to_vec();
        for v in [0.5f32, -0.25, 1.5, 1.0, 2.0, 3.0] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let path = tmp("bin.ply");
        std::fs::write(&path, bytes).unwrap();
        let (cloud, faces) = read_ply(&path).unwrap();
        assert!(cloud.colors.is_none() && faces.is_empty());
        assert_eq!(cloud.points_m[1], Point3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn corrupt_ply_is_named() {
        let path = tmp("bad.ply");
        std::fs::write(&path, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nend_header\n1 2\n3 4\n")
            .unwrap();
        let msg = read_ply(&path).unwrap_err().to_string();
        assert!(msg.contains("bad.ply") && msg.contains("`z`"), "{msg}");
        std::fs::write(
            &path,
            "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1 2 3\n",
        )
        .unwrap();
        assert!(matches!(read_ply(&path), Err(CloudError::Format { .. })));
        std::fs::write(&path, "not a ply").unwrap();
        assert!(read_ply(&path)
            .unwrap_err()
            .to_string()
            .contains("not a readable PLY"));
    }
}
