//! Reading room meshes: OBJ and STL (mesh-loader), PLY (ply-rs-bw), glTF and GLB (gltf).
//!
//! Every reader returns the same [`MeshData`]: positions in the file's own units and axes,
//! triangles, and per-vertex colours when the file has them. Errors name the file and say what
//! to do about it (a compressed glTF names its extension and how to re-export without it).

use std::path::Path;

use glam::{DMat4, DVec3};

/// A triangle mesh as read from a file (file units and axes).
#[derive(Debug, Clone, Default)]
pub struct MeshData {
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// One linear RGB colour per vertex, when the file has them.
    pub colors: Option<Vec<[f32; 3]>>,
    /// The first material's base colour (glTF), or a neutral grey.
    pub base_color: [f32; 3],
}

/// The neutral colour of a mesh without colours.
pub const DEFAULT_MESH_COLOR: [f32; 3] = [0.72, 0.70, 0.66];

/// glTF extensions that compress geometry and cannot be read here.
const COMPRESSION_EXTENSIONS: [&str; 3] = [
    "KHR_draco_mesh_compression",
    "EXT_meshopt_compression",
    "KHR_mesh_quantization",
];

/// Reads a room mesh by its extension: `.obj`, `.stl`, `.ply`, `.glb`, `.gltf`.
pub fn read_mesh(path: &Path) -> Result<MeshData, String> {
    let file = path.display();
    if !path.is_file() {
        return Err(format!("{file}: no such file"));
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let mesh = match ext.as_str() {
        "obj" | "stl" => read_with_mesh_loader(path)?,
        "ply" => read_ply(path)?,
        "glb" | "gltf" => read_gltf(path)?,
        other => {
            return Err(format!(
                "{file}: unsupported mesh format {:?} (use .obj, .stl, .ply, .glb or .gltf)",
                other
            ));
        }
    };
    check(&mesh).map_err(|e| format!("{file}: {e}"))?;
    Ok(mesh)
}

/// Empty meshes, indices out of range and non-finite vertices are refused.
fn check(mesh: &MeshData) -> Result<(), String> {
    if mesh.triangles.is_empty() || mesh.positions.is_empty() {
        return Err("the mesh has no triangles".into());
    }
    let n = mesh.positions.len();
    if let Some(t) = mesh
        .triangles
        .iter()
        .find(|t| t.iter().any(|&i| i as usize >= n))
    {
        return Err(format!(
            "a triangle names vertex {} but the mesh has {n} vertices",
            t.iter().max().copied().unwrap_or(0)
        ));
    }
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(format!(
            "vertex {i} is not a finite number ({}); repair or re-export the mesh",
            mesh.positions[i]
        ));
    }
    Ok(())
}

fn read_with_mesh_loader(path: &Path) -> Result<MeshData, String> {
    let scene = mesh_loader::Loader::default()
        .merge_meshes(true)
        .load(path)
        .map_err(|e| format!("{}: cannot read the mesh: {e}", path.display()))?;
    let mut out = MeshData {
        base_color: DEFAULT_MESH_COLOR,
        ..MeshData::default()
    };
    let mut colors = Vec::new();
    let mut all_colored = true;
    for m in &scene.meshes {
        let base = out.positions.len() as u32;
        out.positions.extend(
            m.vertices
                .iter()
                .map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)),
        );
        if m.colors[0].len() == m.vertices.len() {
            colors.extend(m.colors[0].iter().map(|c| [c[0], c[1], c[2]]));
        } else {
            all_colored = false;
        }
        crate::robot::mesh::push_faces(
            path,
            &m.faces,
            m.vertices.len() as u32,
            base,
            &mut out.triangles,
        )?;
    }
    if all_colored && !colors.is_empty() && colors.len() == out.positions.len() {
        out.colors = Some(colors);
    }
    Ok(out)
}

fn ply_number(p: &ply_rs_bw::ply::Property) -> Option<f64> {
    use ply_rs_bw::ply::Property as P;
    Some(match *p {
        P::Char(v) => v as f64,
        P::UChar(v) => v as f64,
        P::Short(v) => v as f64,
        P::UShort(v) => v as f64,
        P::Int(v) => v as f64,
        P::UInt(v) => v as f64,
        P::Float(v) => v as f64,
        P::Double(v) => v,
        _ => return None,
    })
}

fn ply_list(p: &ply_rs_bw::ply::Property) -> Option<Vec<i64>> {
    use ply_rs_bw::ply::Property as P;
    Some(match p {
        P::ListChar(v) => v.iter().map(|&x| x as i64).collect(),
        P::ListUChar(v) => v.iter().map(|&x| x as i64).collect(),
        P::ListShort(v) => v.iter().map(|&x| x as i64).collect(),
        P::ListUShort(v) => v.iter().map(|&x| x as i64).collect(),
        P::ListInt(v) => v.iter().map(|&x| x as i64).collect(),
        P::ListUInt(v) => v.iter().map(|&x| x as i64).collect(),
        _ => return None,
    })
}

fn read_ply(path: &Path) -> Result<MeshData, String> {
    use ply_rs_bw::parser::Parser;
    use ply_rs_bw::ply::DefaultElement;
    let file = path.display();
    let f = std::fs::File::open(path).map_err(|e| format!("{file}: {e}"))?;
    let mut reader = std::io::BufReader::new(f);
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut reader)
        .map_err(|e| format!("{file}: cannot read the PLY file: {e}"))?;
    let vertices = ply
        .payload
        .get("vertex")
        .ok_or_else(|| format!("{file}: the PLY file has no `vertex` element"))?;
    let mut out = MeshData {
        base_color: DEFAULT_MESH_COLOR,
        ..MeshData::default()
    };
    let mut colors = Vec::with_capacity(vertices.len());
    for (i, v) in vertices.iter().enumerate() {
        let coord = |k: &str| {
            v.get(k)
                .and_then(ply_number)
                .ok_or_else(|| format!("{file}: vertex {i} has no number `{k}`"))
        };
        out.positions
            .push(DVec3::new(coord("x")?, coord("y")?, coord("z")?));
        if let (Some(r), Some(g), Some(b)) = (
            v.get("red").and_then(ply_number),
            v.get("green").and_then(ply_number),
            v.get("blue").and_then(ply_number),
        ) {
            let s = |c: f64| srgb_to_linear((c / 255.0) as f32);
            colors.push([s(r), s(g), s(b)]);
        }
    }
    if colors.len() == out.positions.len() && !colors.is_empty() {
        out.colors = Some(colors);
    }
    let faces = ply.payload.get("face").map(|f| f.as_slice()).unwrap_or(&[]);
    for (i, f) in faces.iter().enumerate() {
        let list = f
            .get("vertex_indices")
            .or_else(|| f.get("vertex_index"))
            .and_then(ply_list)
            .ok_or_else(|| format!("{file}: face {i} has no `vertex_indices` list"))?;
        if list.iter().any(|&k| k < 0 || k > u32::MAX as i64) {
            return Err(format!("{file}: face {i} has a negative vertex index"));
        }
        // A polygon as a fan.
        for k in 1..list.len().saturating_sub(1) {
            out.triangles
                .push([list[0] as u32, list[k] as u32, list[k + 1] as u32]);
        }
    }
    Ok(out)
}

fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn read_gltf(path: &Path) -> Result<MeshData, String> {
    let file = path.display();
    let bytes = std::fs::read(path).map_err(|e| format!("{file}: {e}"))?;
    let gltf = gltf::Gltf::from_slice_without_validation(&bytes)
        .map_err(|e| format!("{file}: cannot read the glTF file: {e}"))?;
    for ext in gltf.extensions_used().chain(gltf.extensions_required()) {
        if COMPRESSION_EXTENSIONS.contains(&ext) {
            return Err(format!(
                "{file}: the glTF uses {ext} (compressed geometry), which cannot be read; \
                 re-export it without compression, e.g. in Blender: File → Export → glTF 2.0, \
                 uncheck Compression (Draco) and quantization, or `gltf-transform copy` \
                 without `--compress`"
            ));
        }
    }
    let gltf = gltf::Gltf::from_slice(&bytes).map_err(|e| format!("{file}: invalid glTF: {e}"))?;
    // Buffers: the GLB blob, or files and data URIs next to the .gltf.
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for b in gltf.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                format!("{file}: buffer {} refers to a missing GLB chunk", b.index())
            })?,
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, data) = rest.split_once(";base64,").ok_or_else(|| {
                        format!(
                            "{file}: buffer {} has a data URI that is not base64",
                            b.index()
                        )
                    })?;
                    use base64::Engine;
                    base64::engine::general_purpose::STANDARD
                        .decode(data)
                        .map_err(|e| format!("{file}: buffer {}: {e}", b.index()))?
                } else {
                    let p = dir.join(uri);
                    std::fs::read(&p).map_err(|e| {
                        format!("{file}: buffer {} ({}): {e}", b.index(), p.display())
                    })?
                }
            }
        };
        if data.len() < b.length() {
            return Err(format!(
                "{file}: buffer {} has {} bytes, the file says {}",
                b.index(),
                data.len(),
                b.length()
            ));
        }
        buffers.push(data);
    }
    let mut out = MeshData {
        base_color: DEFAULT_MESH_COLOR,
        ..MeshData::default()
    };
    let mut colors: Vec<[f32; 3]> = Vec::new();
    let mut all_colored = true;
    let mut first_material = true;
    let mut visit: Vec<(gltf::Node, DMat4)> = Vec::new();
    let roots: Vec<gltf::Node> = match gltf.default_scene().or_else(|| gltf.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => gltf.nodes().collect(),
    };
    for n in roots {
        visit.push((n, DMat4::IDENTITY));
    }
    let mut guard = 0usize;
    while let Some((node, parent)) = visit.pop() {
        guard += 1;
        if guard > 1_000_000 {
            return Err(format!("{file}: the node hierarchy has a cycle"));
        }
        let m = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(|v| v as f64)));
        let world = parent * m;
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    continue;
                }
                if first_material {
                    let c = prim.material().pbr_metallic_roughness().base_color_factor();
                    out.base_color = [c[0], c[1], c[2]];
                    first_material = false;
                }
                let reader = prim.reader(|b| buffers.get(b.index()).map(|v| v.as_slice()));
                let Some(pos) = reader.read_positions() else {
                    continue;
                };
                let base = out.positions.len() as u32;
                let before = out.positions.len();
                out.positions.extend(pos.map(|p| {
                    world.transform_point3(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
                }));
                let n = (out.positions.len() - before) as u32;
                match reader.read_colors(0) {
                    Some(c) => colors.extend(c.into_rgb_f32()),
                    None => all_colored = false,
                }
                match reader.read_indices() {
                    Some(ix) => {
                        let ix: Vec<u32> = ix.into_u32().collect();
                        for t in ix.chunks_exact(3) {
                            if t.iter().any(|&i| i >= n) {
                                return Err(format!(
                                    "{file}: mesh {} has an index past its {n} vertices",
                                    mesh.index()
                                ));
                            }
                            out.triangles.push([t[0] + base, t[1] + base, t[2] + base]);
                        }
                    }
                    None => {
                        for k in (0..n.saturating_sub(2)).step_by(3) {
                            out.triangles.push([base + k, base + k + 1, base + k + 2]);
                        }
                    }
                }
            }
        }
        for c in node.children() {
            visit.push((c, world));
        }
    }
    if all_colored && colors.len() == out.positions.len() && !colors.is_empty() {
        out.colors = Some(colors);
    }
    Ok(out)
}

/// Writes a mesh as Wavefront OBJ (with `v x y z r g b` colours when given).
pub fn write_obj(path: &Path, mesh: &MeshData) -> Result<(), String> {
    use std::fmt::Write as _;
    let mut s = String::with_capacity(mesh.positions.len() * 40 + mesh.triangles.len() * 24);
    s.push_str("# TOC Studio room mesh (metres, z up)\n");
    for (i, p) in mesh.positions.iter().enumerate() {
        match &mesh.colors {
            Some(c) => {
                let c = c[i];
                let _ = writeln!(s, "v {} {} {} {} {} {}", p.x, p.y, p.z, c[0], c[1], c[2]);
            }
            None => {
                let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
            }
        }
    }
    for t in &mesh.triangles {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    crate::util::write_atomic(path, s.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes a mesh as binary little-endian PLY (float positions, uchar colours when given).
pub fn write_ply(path: &Path, mesh: &MeshData) -> Result<(), String> {
    let mut out: Vec<u8> = Vec::new();
    let mut header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment TOC Studio room mesh (metres, z up)\n\
         element vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
        mesh.positions.len()
    );
    if mesh.colors.is_some() {
        header.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    header.push_str(&format!(
        "element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
        mesh.triangles.len()
    ));
    out.extend_from_slice(header.as_bytes());
    for (i, p) in mesh.positions.iter().enumerate() {
        for v in [p.x, p.y, p.z] {
            out.extend_from_slice(&(v as f32).to_le_bytes());
        }
        if let Some(c) = &mesh.colors {
            for v in c[i] {
                out.push((linear_to_srgb(v) * 255.0).round().clamp(0.0, 255.0) as u8);
            }
        }
    }
    for t in &mesh.triangles {
        out.push(3);
        for i in t {
            out.extend_from_slice(&i.to_le_bytes());
        }
    }
    crate::util::write_atomic(path, &out).map_err(|e| format!("{}: {e}", path.display()))
}

/// Linear to sRGB (the transfer curve), clamped to 0…1.
pub(crate) fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Writes a mesh as a binary glTF (one mesh, one node, z up as the file's +y is not applied:
/// the scene's `up: Z` reads it back; positions f32, optional COLOR_0).
pub fn write_glb(path: &Path, mesh: &MeshData) -> Result<(), String> {
    let mut bin: Vec<u8> = Vec::new();
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in &mesh.positions {
        let v = [p.x as f32, p.y as f32, p.z as f32];
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
            bin.extend_from_slice(&v[k].to_le_bytes());
        }
    }
    let pos_len = bin.len();
    let col_off = bin.len();
    if let Some(c) = &mesh.colors {
        for c in c {
            for v in c {
                bin.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    let col_len = bin.len() - col_off;
    let idx_off = bin.len();
    for t in &mesh.triangles {
        for i in t {
            bin.extend_from_slice(&i.to_le_bytes());
        }
    }
    let idx_len = bin.len() - idx_off;
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let n = mesh.positions.len();
    let color_attr = if mesh.colors.is_some() {
        ", \"COLOR_0\": 1"
    } else {
        ""
    };
    let mut views =
        format!("{{\"buffer\":0,\"byteOffset\":0,\"byteLength\":{pos_len},\"target\":34962}}");
    let mut accessors = format!(
        "{{\"bufferView\":0,\"componentType\":5126,\"count\":{n},\"type\":\"VEC3\",\
         \"min\":[{},{},{}],\"max\":[{},{},{}]}}",
        lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
    );
    let idx_view = if mesh.colors.is_some() {
        views.push_str(&format!(
            ",{{\"buffer\":0,\"byteOffset\":{col_off},\"byteLength\":{col_len},\"target\":34962}}"
        ));
        accessors.push_str(&format!(
            ",{{\"bufferView\":1,\"componentType\":5126,\"count\":{n},\"type\":\"VEC3\"}}"
        ));
        2
    } else {
        1
    };
    views.push_str(&format!(
        ",{{\"buffer\":0,\"byteOffset\":{idx_off},\"byteLength\":{idx_len},\"target\":34963}}"
    ));
    let idx_accessor = if mesh.colors.is_some() { 2 } else { 1 };
    accessors.push_str(&format!(
        ",{{\"bufferView\":{idx_view},\"componentType\":5125,\"count\":{},\"type\":\"SCALAR\"}}",
        mesh.triangles.len() * 3
    ));
    let c = mesh.base_color;
    let json = format!(
        "{{\"asset\":{{\"version\":\"2.0\",\"generator\":\"TOC Studio room-mesh\"}},\
         \"scene\":0,\"scenes\":[{{\"nodes\":[0]}}],\"nodes\":[{{\"mesh\":0,\"name\":\"room\"}}],\
         \"materials\":[{{\"pbrMetallicRoughness\":{{\"baseColorFactor\":[{},{},{},1.0],\
         \"metallicFactor\":0.0,\"roughnessFactor\":0.9}}}}],\
         \"meshes\":[{{\"primitives\":[{{\"attributes\":{{\"POSITION\":0{color_attr}}},\
         \"indices\":{idx_accessor},\"material\":0}}]}}],\
         \"buffers\":[{{\"byteLength\":{}}}],\"bufferViews\":[{views}],\"accessors\":[{accessors}]}}",
        c[0],
        c[1],
        c[2],
        bin.len()
    );
    let mut json = json.into_bytes();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    crate::util::write_atomic(path, &out).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes by extension (`.obj`, `.ply`, `.glb`).
pub fn write_mesh(path: &Path, mesh: &MeshData) -> Result<(), String> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("obj") => write_obj(path, mesh),
        Some("ply") => write_ply(path, mesh),
        Some("glb") => write_glb(path, mesh),
        _ => Err(format!(
            "{}: write .obj, .ply or .glb (the extension picks the format)",
            path.display()
        )),
    }
}
