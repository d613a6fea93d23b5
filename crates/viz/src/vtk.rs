//! VTK XML PolyData (`.vtp`) of a [`Frame`] and the `.pvd` collection that makes ParaView play
//! a run as a time series.
//!
//! Written by hand: the one Rust crate for VTK files, `vtkio`, has been at a release candidate
//! (0.7.0-rc) for years; the subset needed here (points, polylines, point and cell data, one
//! field value) is short, and `tests/python/test_vtk.py` reads what this writes with the real
//! VTK library. Points are spheres; one polyline per cell runs along its spheres (ParaView's
//! Tube filter draws the cells from them). Raw appended binary by default (compact, fast, read by
//! VTK and ParaView); inline base64 ([`Encoding::Base64`]) for readers that insist on valid XML
//! text.

use crate::frame::{Frame, NO_PARENT};
use anyhow::Result;
use base64::Engine;
use std::io::Write;

/// How the arrays are stored in the `.vtp`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// One raw binary block after the XML (`<AppendedData encoding="raw">`).
    Appended,
    /// Each array inline, base64 (`format="binary"`).
    Base64,
}

/// One data array: VTK type name, components, little-endian bytes.
struct Array {
    name: &'static str,
    kind: &'static str,
    components: usize,
    bytes: Vec<u8>,
}

fn f32s(name: &'static str, components: usize, v: impl Iterator<Item = f32>) -> Array {
    Array {
        name,
        kind: "Float32",
        components,
        bytes: v.flat_map(f32::to_le_bytes).collect(),
    }
}

fn i64s(name: &'static str, v: impl Iterator<Item = i64>) -> Array {
    Array {
        name,
        kind: "Int64",
        components: 1,
        bytes: v.flat_map(i64::to_le_bytes).collect(),
    }
}

fn i32s(name: &'static str, v: impl Iterator<Item = i32>) -> Array {
    Array {
        name,
        kind: "Int32",
        components: 1,
        bytes: v.flat_map(i32::to_le_bytes).collect(),
    }
}

fn u8s(name: &'static str, v: impl Iterator<Item = u8>) -> Array {
    Array {
        name,
        kind: "UInt8",
        components: 1,
        bytes: v.collect(),
    }
}

/// The names of the point-data arrays, in the file's order (for the docs and the tests).
pub const POINT_ARRAYS: [&str; 15] = [
    "cell_id",
    "sphere",
    "radius",
    "height",
    "velocity",
    "force",
    "vertical_load",
    "peripheral",
    "invading_cell",
    "invading_sphere",
    "cell_length",
    "cell_age",
    "founder",
    "generation",
    "parent_id",
];

fn point_arrays(f: &Frame) -> Vec<Array> {
    let n = f.spheres();
    let owner = f.owner();
    let cell = |i: usize| &f.cells[owner[i] as usize];
    let invader_id = f.invader.map(|(id, _)| id);
    let invader_sphere = f.invader_sphere();
    let i3 = |a: &[f32], b: &[f32], c: &[f32]| {
        (0..n)
            .flat_map(|i| [a[i], b[i], c[i]])
            .collect::<Vec<f32>>()
    };
    vec![
        i64s("cell_id", (0..n).map(|i| cell(i).id as i64)),
        i32s("sphere", (0..n).map(|i| i as i32 - cell(i).first as i32)),
        f32s("radius", 1, (0..n).map(|_| f.sphere_radius as f32)),
        f32s("height", 1, f.gap.iter().copied()),
        f32s("velocity", 3, i3(&f.vx, &f.vy, &f.vz).into_iter()),
        f32s("force", 3, i3(&f.fx, &f.fy, &f.fz).into_iter()),
        f32s("vertical_load", 1, f.load.iter().copied()),
        u8s("peripheral", (0..n).map(|i| cell(i).peripheral as u8)),
        u8s(
            "invading_cell",
            (0..n).map(|i| (Some(cell(i).id) == invader_id) as u8),
        ),
        u8s(
            "invading_sphere",
            (0..n).map(|i| (Some(i) == invader_sphere) as u8),
        ),
        f32s("cell_length", 1, (0..n).map(|i| cell(i).length_um)),
        f32s(
            "cell_age",
            1,
            (0..n).map(|i| (f.time_min - cell(i).birth_min) as f32),
        ),
        i32s("founder", (0..n).map(|i| cell(i).founder as i32)),
        i32s("generation", (0..n).map(|i| cell(i).generation)),
        i64s(
            "parent_id",
            (0..n).map(|i| match cell(i).parent {
                NO_PARENT => -1,
                p => p as i64,
            }),
        ),
    ]
}

/// Writes `frame` as VTK XML PolyData.
pub fn write_vtp(frame: &Frame, w: &mut impl Write, encoding: Encoding) -> Result<()> {
    let n = frame.spheres();
    let points = f32s(
        "Points",
        3,
        (0..n).flat_map(|i| [frame.x[i], frame.y[i], frame.z[i]]),
    );
    let connectivity = i64s("connectivity", 0..n as i64);
    let mut end = 0i64;
    let offsets = i64s(
        "offsets",
        frame.cells.iter().map(|c| {
            end += c.count as i64;
            end
        }),
    );
    let time = Array {
        name: "TimeValue",
        kind: "Float64",
        components: 1,
        bytes: frame.time_min.to_le_bytes().to_vec(),
    };
    let line_ids = i64s("cell_id", frame.cells.iter().map(|c| c.id as i64));
    let pd = point_arrays(frame);

    let mut xml = String::new();
    let mut appended: Vec<u8> = Vec::new();
    let mut array = |xml: &mut String, a: &Array, tuples: Option<usize>| {
        let tuples = tuples
            .map(|t| format!(" NumberOfTuples=\"{t}\""))
            .unwrap_or_default();
        let head = format!(
            "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\"{tuples}",
            a.kind, a.name, a.components
        );
        let size = (a.bytes.len() as u64).to_le_bytes();
        match encoding {
            Encoding::Appended => {
                xml.push_str(&format!(
                    "{head} format=\"appended\" offset=\"{}\"/>\n",
                    appended.len()
                ));
                appended.extend(size);
                appended.extend(&a.bytes);
            }
            Encoding::Base64 => {
                // The size header and the data are encoded one after the other, as VTK does.
                let b64 = base64::engine::general_purpose::STANDARD;
                xml.push_str(&format!(
                    "{head} format=\"binary\">{}{}</DataArray>\n",
                    b64.encode(size),
                    b64.encode(&a.bytes)
                ));
            }
        }
    };
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str("<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n");
    xml.push_str("<FieldData>\n");
    array(&mut xml, &time, Some(1));
    xml.push_str("</FieldData>\n");
    xml.push_str(&format!(
        "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
        frame.cells.len()
    ));
    xml.push_str("<PointData Scalars=\"height\" Vectors=\"velocity\">\n");
    for a in &pd {
        array(&mut xml, a, None);
    }
    xml.push_str("</PointData>\n<CellData Scalars=\"cell_id\">\n");
    array(&mut xml, &line_ids, None);
    xml.push_str("</CellData>\n<Points>\n");
    array(&mut xml, &points, None);
    xml.push_str("</Points>\n<Lines>\n");
    array(&mut xml, &connectivity, None);
    array(&mut xml, &offsets, None);
    xml.push_str("</Lines>\n</Piece>\n</PolyData>\n");
    w.write_all(xml.as_bytes())?;
    if encoding == Encoding::Appended {
        w.write_all(b"<AppendedData encoding=\"raw\">\n_")?;
        w.write_all(&appended)?;
        w.write_all(b"\n</AppendedData>\n")?;
    }
    w.write_all(b"</VTKFile>\n")?;
    Ok(())
}

/// The `.pvd` collection: (simulated time in minutes, file relative to the `.pvd`).
pub fn write_pvd(entries: &[(f64, String)], w: &mut impl Write) -> Result<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (t, file) in entries {
        s.push_str(&format!(
            "<DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
            xml_escape(file)
        ));
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    w.write_all(s.as_bytes())?;
    Ok(())
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::tests::two_cells;

    #[test]
    fn appended_offsets_point_at_their_size_headers() {
        let f = two_cells();
        let mut out = Vec::new();
        write_vtp(&f, &mut out, Encoding::Appended).unwrap();
        let start = out.windows(2).position(|w| w == b"\n_").unwrap() + 2;
        let text = String::from_utf8_lossy(&out[..start]).to_string();
        // The Points array: 5 points × 3 × 4 bytes behind its offset.
        let at = text.find("Name=\"Points\"").unwrap();
        let off: usize = text[at..].split("offset=\"").nth(1).unwrap()[..]
            .split('"')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let size = u64::from_le_bytes(out[start + off..start + off + 8].try_into().unwrap());
        assert_eq!(size, 60);
        let x1 = f32::from_le_bytes(out[start + off + 20..start + off + 24].try_into().unwrap());
        assert_eq!(x1, 1.0);
        for name in POINT_ARRAYS {
            assert!(text.contains(&format!("Name=\"{name}\"")), "{name}");
        }
    }
}
