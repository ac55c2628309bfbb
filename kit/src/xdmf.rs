//! `run.xdmf`: an XDMF 3 index over the HDF5 snapshots, so ParaView (or
//! VisIt) opens the fluid fields and the particles of every snapshot as a
//! time series. The heavy data stay in the HDF5 files; this file only
//! describes them (<https://www.xdmf.org/index.php/XDMF_Model_and_Format>).

use std::fmt::Write;
use std::path::Path;

use crate::output::OutputError;

fn h5err(context: &str) -> impl Fn(hdf5::Error) -> OutputError + '_ {
    move |e| OutputError(format!("{context}: {e}"))
}

/// Snapshot groups (`/<kind>/<step>`) of a file with their times, in step order.
fn snapshots(file: &hdf5::File, kind: &str) -> Result<Vec<(String, f64)>, OutputError> {
    let Ok(group) = file.group(kind) else {
        return Ok(Vec::new());
    };
    let mut names = group.member_names().map_err(h5err("listing snapshots"))?;
    names.sort();
    names
        .into_iter()
        .map(|name| {
            let g = group.group(&name).map_err(h5err("opening a snapshot"))?;
            let t: f64 = g
                .attr("time")
                .and_then(|a| a.read_scalar())
                .map_err(h5err("reading a snapshot time"))?;
            Ok((name, t))
        })
        .collect()
}

fn dims(shape: &[usize]) -> String {
    shape
        .iter()
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Writes `dir/run.xdmf` describing the snapshots in `dir/<particles_file>`
/// and `dir/<fields_file>` (either may be absent). Returns the number of
/// time steps described.
pub fn write_xdmf(
    dir: &Path,
    particles_file: &str,
    fields_file: &str,
) -> Result<usize, OutputError> {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n  <Domain>\n");
    let mut count = 0;
    let fields_path = dir.join(fields_file);
    if fields_path.exists() {
        let f = hdf5::File::open(&fields_path).map_err(h5err("opening the fields file"))?;
        let snaps = snapshots(&f, "fields")?;
        count = count.max(snaps.len());
        if !snaps.is_empty() {
            x.push_str(
                "    <Grid Name=\"fluid\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
            );
            for (step, time) in &snaps {
                let _ = writeln!(
                    x,
                    "      <Grid Name=\"fluid {step}\" GridType=\"Collection\" CollectionType=\"Spatial\">"
                );
                let _ = writeln!(x, "        <Time Value=\"{time:e}\"/>");
                let g = f
                    .group(&format!("fields/{step}"))
                    .map_err(h5err("opening a field snapshot"))?;
                for name in ["p", "u", "v", "w", "velocity"] {
                    let Ok(d) = g.dataset(name) else { continue };
                    let shape = d.shape();
                    // A vector per cell (nz, ny, nx, 3): the mesh is its first three axes.
                    let (mesh, kind) = if shape.len() == 4 {
                        (&shape[..3], "Vector")
                    } else {
                        (&shape[..], "Scalar")
                    };
                    let origin: Vec<f64> = d
                        .attr("origin")
                        .and_then(|a| a.read_raw())
                        .map_err(h5err("origin"))?;
                    let spacing: Vec<f64> = d
                        .attr("spacing")
                        .and_then(|a| a.read_raw())
                        .map_err(h5err("spacing"))?;
                    // XDMF orders vectors z, y, x for a (nz, ny, nx) C-order array.
                    let _ = writeln!(x, "        <Grid Name=\"{name}\" GridType=\"Uniform\">");
                    let _ = writeln!(
                        x,
                        "          <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"{}\"/>",
                        dims(mesh)
                    );
                    let _ = writeln!(x, "          <Geometry GeometryType=\"ORIGIN_DXDYDZ\">");
                    let _ = writeln!(
                        x,
                        "            <DataItem Dimensions=\"3\" Format=\"XML\">{:e} {:e} {:e}</DataItem>",
                        origin[2], origin[1], origin[0]
                    );
                    let _ = writeln!(
                        x,
                        "            <DataItem Dimensions=\"3\" Format=\"XML\">{:e} {:e} {:e}</DataItem>",
                        spacing[2], spacing[1], spacing[0]
                    );
                    let _ = writeln!(x, "          </Geometry>");
                    let _ = writeln!(
                        x,
                        "          <Attribute Name=\"{name}\" AttributeType=\"{kind}\" Center=\"Node\">"
                    );
                    let _ = writeln!(
                        x,
                        "            <DataItem Dimensions=\"{}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{fields_file}:/fields/{step}/{name}</DataItem>",
                        dims(&shape)
                    );
                    let _ = writeln!(x, "          </Attribute>\n        </Grid>");
                }
                x.push_str("      </Grid>\n");
            }
            x.push_str("    </Grid>\n");
        }
    }
    let particles_path = dir.join(particles_file);
    if particles_path.exists() {
        let f = hdf5::File::open(&particles_path).map_err(h5err("opening the particles file"))?;
        let snaps = snapshots(&f, "particles")?;
        count = count.max(snaps.len());
        if !snaps.is_empty() {
            x.push_str("    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
            for (step, time) in &snaps {
                let g = f
                    .group(&format!("particles/{step}"))
                    .map_err(h5err("opening a particle snapshot"))?;
                let n = g.dataset("id").map_err(h5err("particle ids"))?.size();
                let path = |name: &str| format!("{particles_file}:/particles/{step}/{name}");
                let _ = writeln!(
                    x,
                    "      <Grid Name=\"particles {step}\" GridType=\"Uniform\">"
                );
                let _ = writeln!(x, "        <Time Value=\"{time:e}\"/>");
                let _ = writeln!(
                    x,
                    "        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{n}\" NodesPerElement=\"1\"/>"
                );
                let _ = writeln!(x, "        <Geometry GeometryType=\"XYZ\">");
                let _ = writeln!(
                    x,
                    "          <DataItem Dimensions=\"{n} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{}</DataItem>",
                    path("position")
                );
                let _ = writeln!(x, "        </Geometry>");
                let _ = writeln!(
                    x,
                    "        <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">"
                );
                let _ = writeln!(
                    x,
                    "          <DataItem Dimensions=\"{n}\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{}</DataItem>",
                    path("radius")
                );
                let _ = writeln!(x, "        </Attribute>");
                for name in [
                    "velocity",
                    "angular_velocity",
                    "force_hydro",
                    "torque_hydro",
                ] {
                    let _ = writeln!(
                        x,
                        "        <Attribute Name=\"{name}\" AttributeType=\"Vector\" Center=\"Node\">"
                    );
                    let _ = writeln!(
                        x,
                        "          <DataItem Dimensions=\"{n} 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">{}</DataItem>",
                        path(name)
                    );
                    let _ = writeln!(x, "        </Attribute>");
                }
                x.push_str("      </Grid>\n");
            }
            x.push_str("    </Grid>\n");
        }
    }
    x.push_str("  </Domain>\n</Xdmf>\n");
    let path = dir.join("run.xdmf");
    std::fs::write(&path, x)
        .map_err(|e| OutputError(format!("cannot write {}: {e}", path.display())))?;
    Ok(count)
}
