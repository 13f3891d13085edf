//! VTK XML output (`.vtu`, `.pvtu`, `.pvd`) that ParaView, VTK and meshio read.
//!
//! Why this format: the XML UnstructuredGrid format is the one format that ParaView, the VTK
//! readers and meshio all read for the cells we need (bilinear and biquadratic quadrilaterals,
//! trilinear and triquadratic hexahedra),
//! it has a parallel flavour (`.pvtu`: one piece file per MPI rank plus a small index) and a time
//! collection (`.pvd`), and it needs no library: a file is a short XML skeleton around arrays.
//!
//! Why base64 binary by default ([`Encoding::Binary`]): it stores every `f64` bit for bit (a
//! decimal rendering has to be chosen carefully to round-trip and is about twice as large), it
//! is about 4/3 of the raw size, and it is still one self-contained text file (no "appended"
//! raw section that text tools and XML parsers choke on). The array layout is VTK's
//! uncompressed inline binary: `base64(header ++ data)`, where the header is the data's byte
//! count as a little-endian `UInt64` (`header_type="UInt64"`, so arrays above 4 GiB still work)
//! and all numbers are written little-endian explicitly (`byte_order="LittleEndian"`) whatever
//! the machine's own byte order. [`Encoding::Ascii`] writes the same file with decimal numbers,
//! which is handy for reading a small mesh by eye while debugging.
//!
//! Why every file goes through [`write_atomically`]: ParaView (or a test, or a post-processing
//! script) may open a file while the solver is still writing it, and a solver killed half way
//! through a write must not leave a truncated file under the final name. Each file is therefore
//! built completely in memory, written to a temporary file in the same folder, flushed to disk,
//! and renamed over the final name, so a reader sees either the old file or the new one.

use std::fmt::Write as _;
use std::io;
use std::path::Path;

use super::atomic::write_atomically;

/// Cell shapes we write, each with VTK's node order, which is what the connectivity must follow
/// (see [`tensor_to_vtk`] for the map from an element's tensor-product node order).
///
/// Quad4 = VTK_QUAD (9), Quad9 = VTK_BIQUADRATIC_QUAD (28): 4 corners counter-clockwise, 4 edge
/// midpoints (0-1, 1-2, 2-3, 3-0), centre:
///
/// ```text
/// 3---6---2
/// |       |
/// 7   8   5
/// |       |
/// 0---4---1
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellKind {
    /// Bilinear quadrilateral, 4 nodes.
    Quad4,
    /// Biquadratic quadrilateral, 9 nodes.
    Quad9,
    /// Trilinear hexahedron, 8 nodes: VTK_HEXAHEDRON (12). The bottom face z = 0 counter-clockwise
    /// seen from +z, then the top face z = 1 in the same order, node 4 above node 0. Parametric
    /// coordinates (vtkHexahedron::GetParametricCoords): 0 (0,0,0), 1 (1,0,0), 2 (1,1,0),
    /// 3 (0,1,0), 4 (0,0,1), 5 (1,0,1), 6 (1,1,1), 7 (0,1,1).
    ///
    /// ```text
    ///     7-------6
    ///    /|      /|       z
    ///   4-------5 |       |  y
    ///   | 3-----|-2       | /
    ///   |/      |/        |/
    ///   0-------1         +---- x
    /// ```
    Hex8,
    /// Triquadratic hexahedron, 27 nodes: VTK_TRIQUADRATIC_HEXAHEDRON (29).
    ///
    /// - 0-7, corners: as [`CellKind::Hex8`];
    /// - 8-19, edge midpoints of the edges (0,1) (1,2) (3,2) (0,3) (bottom), (4,5) (5,6) (7,6)
    ///   (4,7) (top), (0,4) (1,5) (2,6) (3,7) (vertical);
    /// - 20-25, face centres of the faces x = 0, x = 1, y = 0, y = 1, z = 0, z = 1;
    /// - 26, the body centre.
    ///
    /// In layers (each seen from +z, x to the right, y up):
    ///
    /// ```text
    ///   z = 0 (bottom)     z = 1/2 (middle)     z = 1 (top)
    ///   3--10--2           19--23--18           7--14--6
    ///   |      |           |        |           |      |
    ///   11 24  9           20  26  21           15 25  13
    ///   |      |           |        |           |      |
    ///   0---8--1           16--22--17           4--12--5
    /// ```
    ///
    /// Why the face centres are stated by coordinate: the prose of vtkTriQuadraticHexahedron.h
    /// lists the faces of nodes 20-25 as (0,1,5,4), (1,2,6,5), (2,3,7,6), (3,0,4,7), (0,1,2,3),
    /// (4,5,6,7), i.e. y = 0 first, but VTK's code (its parametric coordinates, shape functions
    /// and face table) and the header's own drawing put node 20 on x = 0 and node 22 on y = 0,
    /// as above. What VTK computes with is the code, so that is the order we write.
    Hex27,
}

impl CellKind {
    /// Number of nodes of one cell, i.e. of connectivity entries per cell.
    pub fn nodes_per_cell(self) -> usize {
        match self {
            CellKind::Quad4 => 4,
            CellKind::Quad9 => 9,
            CellKind::Hex8 => 8,
            CellKind::Hex27 => 27,
        }
    }

    /// The VTK cell type id written in the `types` array.
    pub fn vtk_type(self) -> u8 {
        match self {
            CellKind::Quad4 => 9,
            CellKind::Quad9 => 28,
            CellKind::Hex8 => 12,
            CellKind::Hex27 => 29,
        }
    }
}

/// The cell we write for a tensor-product Lagrange element of order 1 or 2 in 2 or 3 dimensions.
///
/// Panics for any other (dim, order): no other element exists in the solver, and a silent
/// fallback would write a file whose cells ParaView draws wrongly.
pub fn cell_kind(dim: usize, order: usize) -> CellKind {
    match (dim, order) {
        (2, 1) => CellKind::Quad4,
        (2, 2) => CellKind::Quad9,
        (3, 1) => CellKind::Hex8,
        (3, 2) => CellKind::Hex27,
        _ => panic!("no VTK cell for a {dim}-D element of order {order} (only 2-D/3-D, order 1/2)"),
    }
}

/// Corners of VTK's quadrilateral (the first 4) and hexahedron (all 8) on the unit lattice.
const CORNERS: [[usize; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [1, 1, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [1, 1, 1],
    [0, 1, 1],
];

/// VTK_BIQUADRATIC_QUAD's nodes after the corners, each as the corners it is the centre of.
const QUAD9_HIGHER: [&[usize]; 5] = [&[0, 1], &[1, 2], &[3, 2], &[0, 3], &[0, 1, 2, 3]];

/// VTK_TRIQUADRATIC_HEXAHEDRON's nodes after the corners, each as the corners it is the centre
/// of: VTK's edge table, then its face table (x = 0, x = 1, y = 0, y = 1, z = 0, z = 1), then
/// the body. Written as topology rather than coordinates so that the coordinate table in the
/// tests is an independent check of it.
const HEX27_HIGHER: [&[usize]; 19] = [
    &[0, 1],
    &[1, 2],
    &[3, 2],
    &[0, 3],
    &[4, 5],
    &[5, 6],
    &[7, 6],
    &[4, 7],
    &[0, 4],
    &[1, 5],
    &[2, 6],
    &[3, 7],
    &[0, 3, 7, 4],
    &[1, 2, 6, 5],
    &[0, 1, 5, 4],
    &[3, 2, 6, 7],
    &[0, 1, 2, 3],
    &[4, 5, 6, 7],
    &[0, 1, 2, 3, 4, 5, 6, 7],
];

/// For each VTK node of the cell of [`cell_kind`]`(dim, order)`, in VTK's order, the index of
/// that node in our tensor order, where the node with tensor indices (a, b, c) (along x, y, z,
/// each in 0..=order; c = 0 in 2-D) has index (c*m + b)*m + a with m = order + 1. So cell
/// connectivity is `tensor_to_vtk(dim, order).iter().map(|&k| element_nodes[k])`.
///
/// Panics like [`cell_kind`] for an unsupported (dim, order).
pub fn tensor_to_vtk(dim: usize, order: usize) -> Vec<usize> {
    let higher: &[&[usize]] = match cell_kind(dim, order) {
        CellKind::Quad4 | CellKind::Hex8 => &[],
        CellKind::Quad9 => &QUAD9_HIGHER,
        CellKind::Hex27 => &HEX27_HIGHER,
    };
    let m = order + 1;
    let index = |p: [usize; 3]| (p[2] * m + p[1]) * m + p[0];
    let corners = &CORNERS[..1 << dim];
    let mut out: Vec<usize> = corners
        .iter()
        .map(|c| index(c.map(|x| x * order)))
        .collect();
    for set in higher {
        // The centre of corners at 0 or `order` (= 2 here) lies on the lattice: the sum of
        // each coordinate is a multiple of the number of corners.
        let mut sum = [0; 3];
        for &k in *set {
            for (s, &x) in sum.iter_mut().zip(&CORNERS[k]) {
                *s += x * order;
            }
        }
        debug_assert!(sum.iter().all(|s| s % set.len() == 0));
        out.push(index(sum.map(|s| s / set.len())));
    }
    out
}

/// How numeric arrays are written inside the XML.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Encoding {
    /// Base64 of little-endian binary (VTK `format="binary"`): exact, compact. The default.
    #[default]
    Binary,
    /// Decimal text (VTK `format="ascii"`), shortest form that parses back to the same `f64`;
    /// for reading small files by eye. Non-finite values are written as `NaN`, `inf`, `-inf`;
    /// meshio reads them back, but VTK's ASCII parser (9.7) turns `-inf` into `+inf`.
    Ascii,
}

/// A floating-point data array (written as VTK `Float64`): `values` holds `components` numbers
/// per point (or per cell), tuple after tuple, so its length must be `components * count`.
pub struct DataArray<'a> {
    /// The name ParaView shows; unique among the point (or cell) arrays of a piece.
    pub name: &'a str,
    /// 1 for a scalar, 2 or 3 for a vector, ...; at least 1.
    pub components: usize,
    /// `components` values per point (or cell), tuple after tuple.
    pub values: &'a [f64],
}

/// integer cell data (e.g. MPI rank), one value per cell, written as VTK `Int32`.
pub struct IntArray<'a> {
    /// The name ParaView shows; unique among the cell arrays of a piece.
    pub name: &'a str,
    /// One value per cell.
    pub values: &'a [i32],
}

/// One unstructured grid of a single cell kind, with its point and cell data.
pub struct Piece<'a> {
    /// Coordinates; a 2-D mesh sets z = 0.
    pub points: &'a [[f64; 3]],
    /// The shape of every cell of the piece.
    pub kind: CellKind,
    /// nodes_per_cell * n_cells, indices into points
    pub connectivity: &'a [usize],
    /// Every array gives a value (tuple) for every point.
    pub point_data: Vec<DataArray<'a>>,
    /// Every array gives a value (tuple) for every cell.
    pub cell_data: Vec<DataArray<'a>>,
    /// Integer cell arrays, written after `cell_data`; their names share its namespace.
    pub cell_int_data: Vec<IntArray<'a>>,
}

impl Piece<'_> {
    /// Number of cells (connectivity length / nodes per cell).
    pub fn n_cells(&self) -> usize {
        self.connectivity.len() / self.kind.nodes_per_cell()
    }
}

/// Writes one UnstructuredGrid .vtu file, base64 binary encoded (see [`Encoding`]).
///
/// Fails with [`io::ErrorKind::InvalidInput`], before touching the file system, when the
/// connectivity or a data array does not fit the mesh (wrong length, index out of range),
/// when an array name is empty, repeated, or holds control characters.
pub fn write_vtu(path: &Path, piece: &Piece) -> io::Result<()> {
    write_vtu_with(path, piece, Encoding::Binary)
}

/// [`write_vtu`] with a chosen encoding ([`Encoding::Ascii`] for debugging).
pub fn write_vtu_with(path: &Path, piece: &Piece, encoding: Encoding) -> io::Result<()> {
    let contents = vtu_contents(piece, encoding)?;
    write_atomically(path, contents.as_bytes())
}

/// The complete text of the .vtu file that [`write_vtu_with`] writes, with the same validation.
pub fn vtu_contents(piece: &Piece, encoding: Encoding) -> io::Result<String> {
    let n_points = piece.points.len();
    let npc = piece.kind.nodes_per_cell();
    if !piece.connectivity.len().is_multiple_of(npc) {
        return Err(invalid(format!(
            "connectivity has {} entries, which is not a multiple of {} ({:?} nodes per cell)",
            piece.connectivity.len(),
            npc,
            piece.kind
        )));
    }
    let n_cells = piece.n_cells();
    let mut connectivity = Vec::with_capacity(piece.connectivity.len());
    for (i, &node) in piece.connectivity.iter().enumerate() {
        if node >= n_points {
            return Err(invalid(format!(
                "connectivity entry {} (cell {}, local node {}) is {}, out of range for {} points",
                i,
                i / npc,
                i % npc,
                node,
                n_points
            )));
        }
        // node < n_points <= isize::MAX, so it fits in i64.
        connectivity.push(node as i64);
    }
    let offsets: Vec<i64> = (1..=n_cells).map(|c| (c * npc) as i64).collect();
    let types = vec![piece.kind.vtk_type(); n_cells];

    let mut names = Vec::new();
    for a in &piece.point_data {
        check_name("point data", a.name, &mut names)?;
        check_len(
            "point data",
            a.name,
            a.components,
            a.values.len(),
            n_points,
            "points",
        )?;
    }
    names.clear();
    for a in &piece.cell_data {
        check_name("cell data", a.name, &mut names)?;
        check_len(
            "cell data",
            a.name,
            a.components,
            a.values.len(),
            n_cells,
            "cells",
        )?;
    }
    for a in &piece.cell_int_data {
        check_name("cell data", a.name, &mut names)?;
        check_len(
            "integer cell data",
            a.name,
            1,
            a.values.len(),
            n_cells,
            "cells",
        )?;
    }

    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n",
    );
    out.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        out,
        "    <Piece NumberOfPoints=\"{n_points}\" NumberOfCells=\"{n_cells}\">"
    );
    if !piece.point_data.is_empty() {
        out.push_str("      <PointData>\n");
        for a in &piece.point_data {
            data_array(
                &mut out,
                Some(a.name),
                a.components,
                per_line(a.components),
                a.values,
                encoding,
            );
        }
        out.push_str("      </PointData>\n");
    }
    if !piece.cell_data.is_empty() || !piece.cell_int_data.is_empty() {
        out.push_str("      <CellData>\n");
        for a in &piece.cell_data {
            data_array(
                &mut out,
                Some(a.name),
                a.components,
                per_line(a.components),
                a.values,
                encoding,
            );
        }
        for a in &piece.cell_int_data {
            data_array(&mut out, Some(a.name), 1, per_line(1), a.values, encoding);
        }
        out.push_str("      </CellData>\n");
    }
    out.push_str("      <Points>\n");
    data_array(
        &mut out,
        Some("Points"),
        3,
        3,
        piece.points.as_flattened(),
        encoding,
    );
    out.push_str("      </Points>\n");
    out.push_str("      <Cells>\n");
    data_array(
        &mut out,
        Some("connectivity"),
        0,
        npc,
        &connectivity,
        encoding,
    );
    data_array(
        &mut out,
        Some("offsets"),
        0,
        per_line(1),
        &offsets,
        encoding,
    );
    data_array(&mut out, Some("types"), 0, per_line(1), &types, encoding);
    out.push_str("      </Cells>\n");
    out.push_str("    </Piece>\n");
    out.push_str("  </UnstructuredGrid>\n");
    out.push_str("</VTKFile>\n");
    Ok(out)
}

/// Writes a .pvtu that references per-rank piece files (paths relative to the pvtu's folder),
/// declaring the same point/cell arrays (names, components, types) as the pieces.
///
/// The declarations must match what [`write_vtu`] writes into each piece: point and cell arrays
/// are `Float64` with the given number of components, `cell_int_arrays` are `Int32` with one.
/// ParaView reads only the arrays declared here, so an array left out is silently missing.
pub fn write_pvtu(
    path: &Path,
    pieces: &[String],
    point_arrays: &[(&str, usize)],
    cell_arrays: &[(&str, usize)],
    cell_int_arrays: &[&str],
) -> io::Result<()> {
    let contents = pvtu_contents(pieces, point_arrays, cell_arrays, cell_int_arrays)?;
    write_atomically(path, contents.as_bytes())
}

fn pvtu_contents(
    pieces: &[String],
    point_arrays: &[(&str, usize)],
    cell_arrays: &[(&str, usize)],
    cell_int_arrays: &[&str],
) -> io::Result<String> {
    if pieces.is_empty() {
        return Err(invalid("a .pvtu needs at least one piece".to_string()));
    }
    let mut names = Vec::new();
    for &(name, components) in point_arrays {
        check_name("point data", name, &mut names)?;
        check_components("point data", name, components)?;
    }
    names.clear();
    for &(name, components) in cell_arrays {
        check_name("cell data", name, &mut names)?;
        check_components("cell data", name, components)?;
    }
    for &name in cell_int_arrays {
        check_name("cell data", name, &mut names)?;
    }
    for source in pieces {
        check_file_name(source)?;
    }

    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str(
        "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" \
         header_type=\"UInt64\">\n",
    );
    out.push_str("  <PUnstructuredGrid GhostLevel=\"0\">\n");
    if !point_arrays.is_empty() {
        out.push_str("    <PPointData>\n");
        for &(name, components) in point_arrays {
            p_data_array(&mut out, Some(name), f64::VTK_TYPE, components);
        }
        out.push_str("    </PPointData>\n");
    }
    if !cell_arrays.is_empty() || !cell_int_arrays.is_empty() {
        out.push_str("    <PCellData>\n");
        for &(name, components) in cell_arrays {
            p_data_array(&mut out, Some(name), f64::VTK_TYPE, components);
        }
        for &name in cell_int_arrays {
            p_data_array(&mut out, Some(name), i32::VTK_TYPE, 1);
        }
        out.push_str("    </PCellData>\n");
    }
    out.push_str("    <PPoints>\n");
    p_data_array(&mut out, None, f64::VTK_TYPE, 3);
    out.push_str("    </PPoints>\n");
    for source in pieces {
        let _ = writeln!(out, "    <Piece Source=\"{}\"/>", xml_escape(source));
    }
    out.push_str("  </PUnstructuredGrid>\n");
    out.push_str("</VTKFile>\n");
    Ok(out)
}

/// A ParaView time collection (.pvd): (time, relative file path) entries.
///
/// ParaView opens the .pvd as one time-dependent data set and shows `time` on its time axis;
/// the files may be .vtu or .pvtu. Rewrite it after each output step (it is small and the write
/// is atomic) so it always lists exactly the steps that exist. Times must be finite.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> io::Result<()> {
    let contents = pvd_contents(entries)?;
    write_atomically(path, contents.as_bytes())
}

fn pvd_contents(entries: &[(f64, String)]) -> io::Result<String> {
    for (time, file) in entries {
        if !time.is_finite() {
            return Err(invalid(format!("time {time} of '{file}' is not finite")));
        }
        check_file_name(file)?;
    }
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\"?>\n");
    out.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n");
    out.push_str("  <Collection>\n");
    for (time, file) in entries {
        // `{:?}` is the shortest text that parses back to the same f64 (e.g. 0.1, 1e-7).
        let _ = writeln!(
            out,
            "    <DataSet timestep=\"{:?}\" group=\"\" part=\"0\" file=\"{}\"/>",
            time,
            xml_escape(file)
        );
    }
    out.push_str("  </Collection>\n");
    out.push_str("</VTKFile>\n");
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Arrays

/// A number type written into VTK arrays.
trait VtkScalar: Copy {
    /// The VTK `type` attribute.
    const VTK_TYPE: &'static str;
    fn push_le_bytes(self, out: &mut Vec<u8>);
    fn push_text(self, out: &mut String);
}

impl VtkScalar for f64 {
    const VTK_TYPE: &'static str = "Float64";
    fn push_le_bytes(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn push_text(self, out: &mut String) {
        // Debug is the shortest round-trip form and switches to exponents for tiny/huge values.
        let _ = write!(out, "{self:?}");
    }
}

impl VtkScalar for i64 {
    const VTK_TYPE: &'static str = "Int64";
    fn push_le_bytes(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn push_text(self, out: &mut String) {
        let _ = write!(out, "{self}");
    }
}

impl VtkScalar for i32 {
    const VTK_TYPE: &'static str = "Int32";
    fn push_le_bytes(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn push_text(self, out: &mut String) {
        let _ = write!(out, "{self}");
    }
}

impl VtkScalar for u8 {
    const VTK_TYPE: &'static str = "UInt8";
    fn push_le_bytes(self, out: &mut Vec<u8>) {
        out.push(self);
    }
    fn push_text(self, out: &mut String) {
        let _ = write!(out, "{self}");
    }
}

/// Appends one `<DataArray>` element. Like VTK's own writer, it writes `NumberOfComponents`
/// only above 1, the default (so meshio gives scalars shape `(n,)`, not `(n, 1)`). In ASCII mode `per_line` values go on each line (a tuple, or a
/// cell's nodes) so that a small file can be read by eye.
fn data_array<T: VtkScalar>(
    out: &mut String,
    name: Option<&str>,
    components: usize,
    per_line: usize,
    values: &[T],
    encoding: Encoding,
) {
    out.push_str("        <DataArray type=\"");
    out.push_str(T::VTK_TYPE);
    out.push('"');
    if let Some(name) = name {
        let _ = write!(out, " Name=\"{}\"", xml_escape(name));
    }
    if components > 1 {
        let _ = write!(out, " NumberOfComponents=\"{components}\"");
    }
    match encoding {
        Encoding::Binary => {
            out.push_str(" format=\"binary\">\n          ");
            let n_bytes = std::mem::size_of_val(values);
            let mut raw = Vec::with_capacity(8 + n_bytes);
            raw.extend_from_slice(&(n_bytes as u64).to_le_bytes());
            for &v in values {
                v.push_le_bytes(&mut raw);
            }
            base64_encode_into(&raw, out);
            out.push('\n');
        }
        Encoding::Ascii => {
            out.push_str(" format=\"ascii\">\n");
            for tuple in values.chunks(per_line.max(1)) {
                out.push_str("          ");
                for (i, &v) in tuple.iter().enumerate() {
                    if i > 0 {
                        out.push(' ');
                    }
                    v.push_text(out);
                }
                out.push('\n');
            }
        }
    }
    out.push_str("        </DataArray>\n");
}

/// ASCII layout: one tuple per line for vectors and tensors, eight scalars per line otherwise.
fn per_line(components: usize) -> usize {
    if components > 1 {
        components
    } else {
        8
    }
}

/// Appends one `<PDataArray>` declaration of a .pvtu.
fn p_data_array(out: &mut String, name: Option<&str>, vtk_type: &str, components: usize) {
    let _ = write!(out, "      <PDataArray type=\"{vtk_type}\"");
    if let Some(name) = name {
        let _ = write!(out, " Name=\"{}\"", xml_escape(name));
    }
    if components > 1 {
        let _ = write!(out, " NumberOfComponents=\"{components}\"");
    }
    out.push_str("/>\n");
}

// ---------------------------------------------------------------------------------------------
// Validation and text helpers

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

/// Array names must be non-empty, unique within their section (ParaView shows only one of two
/// arrays with the same name) and free of control characters (which XML 1.0 cannot hold).
fn check_name<'n>(what: &str, name: &'n str, seen: &mut Vec<&'n str>) -> io::Result<()> {
    if name.is_empty() {
        return Err(invalid(format!("{what} array with an empty name")));
    }
    if name.chars().any(char::is_control) {
        return Err(invalid(format!(
            "{what} array name {name:?} contains a control character"
        )));
    }
    if seen.contains(&name) {
        return Err(invalid(format!("{what} array name '{name}' is used twice")));
    }
    seen.push(name);
    Ok(())
}

fn check_components(what: &str, name: &str, components: usize) -> io::Result<()> {
    if components == 0 {
        return Err(invalid(format!(
            "{what} array '{name}' has 0 components; it needs at least 1"
        )));
    }
    Ok(())
}

fn check_len(
    what: &str,
    name: &str,
    components: usize,
    len: usize,
    count: usize,
    things: &str,
) -> io::Result<()> {
    check_components(what, name, components)?;
    if components.checked_mul(count) != Some(len) {
        return Err(invalid(format!(
            "{what} array '{name}' has {len} values, expected {components} components * \
             {count} {things} = {}",
            components.saturating_mul(count)
        )));
    }
    Ok(())
}

fn check_file_name(file: &str) -> io::Result<()> {
    if file.is_empty() || file.chars().any(char::is_control) {
        return Err(invalid(format!(
            "file name {file:?} is empty or has a control character"
        )));
    }
    Ok(())
}

/// Escapes text for use inside a double-quoted XML attribute.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

const BASE64_ALPHABET: &[u8; 64] =
    b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Standard base64 (RFC 4648 section 4, with `=` padding), as VTK's readers expect.
fn base64_encode_into(bytes: &[u8], out: &mut String) {
    out.reserve(bytes.len().div_ceil(3) * 4);
    let sextet = |n: u32, shift: u32| BASE64_ALPHABET[((n >> shift) & 63) as usize] as char;
    let mut chunks = bytes.chunks_exact(3);
    for c in &mut chunks {
        let n = (u32::from(c[0]) << 16) | (u32::from(c[1]) << 8) | u32::from(c[2]);
        out.extend([sextet(n, 18), sextet(n, 12), sextet(n, 6), sextet(n, 0)]);
    }
    match *chunks.remainder() {
        [a] => {
            let n = u32::from(a) << 16;
            out.extend([sextet(n, 18), sextet(n, 12), '=', '=']);
        }
        [a, b] => {
            let n = (u32::from(a) << 16) | (u32::from(b) << 8);
            out.extend([sextet(n, 18), sextet(n, 12), sextet(n, 6), '=']);
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;
    use std::path::PathBuf;
    use std::process::Command;

    fn base64(bytes: &[u8]) -> String {
        let mut s = String::new();
        base64_encode_into(bytes, &mut s);
        s
    }

    /// Strict decoder for standard padded base64, only to check the encoder and files.
    fn base64_decode(s: &str) -> Vec<u8> {
        let s = s.as_bytes();
        assert_eq!(
            s.len() % 4,
            0,
            "base64 length {} is not a multiple of 4",
            s.len()
        );
        let value = |c: u8| -> u32 {
            BASE64_ALPHABET
                .iter()
                .position(|&a| a == c)
                .unwrap_or_else(|| panic!("bad base64 character {:?}", c as char))
                as u32
        };
        let mut out = Vec::new();
        for (i, q) in s.chunks(4).enumerate() {
            let last = i + 1 == s.len() / 4;
            let pad = q.iter().rev().take_while(|&&c| c == b'=').count();
            assert!(pad <= 2 && (pad == 0 || last), "misplaced padding");
            let mut n = 0u32;
            for &c in &q[..4 - pad] {
                n = (n << 6) | value(c);
            }
            n <<= 6 * pad as u32;
            let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
            out.extend_from_slice(&bytes[..3 - pad]);
        }
        out
    }

    #[test]
    fn base64_rfc4648_vectors() {
        let vectors = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (plain, encoded) in vectors {
            assert_eq!(base64(plain.as_bytes()), encoded);
            assert_eq!(base64_decode(encoded), plain.as_bytes());
        }
        // The two characters beyond letters and digits, and every byte value round trips.
        assert_eq!(base64(&[0xfb, 0xff, 0xbf]), "+/+/");
        let all: Vec<u8> = (0..=255).collect();
        for len in 0..all.len() {
            assert_eq!(base64_decode(&base64(&all[..len])), &all[..len]);
        }
    }

    // ---- a minimal XML reader, enough to check our own files --------------------------------

    #[derive(Debug)]
    struct Element {
        name: String,
        attrs: Vec<(String, String)>,
        children: Vec<Element>,
        text: String,
    }

    impl Element {
        fn attr(&self, key: &str) -> Option<&str> {
            self.attrs
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v.as_str())
        }
        fn child(&self, name: &str) -> &Element {
            let mut found = self.children.iter().filter(|c| c.name == name);
            let c = found
                .next()
                .unwrap_or_else(|| panic!("no <{name}> in <{}>", self.name));
            assert!(found.next().is_none(), "two <{name}> in <{}>", self.name);
            c
        }
        fn named_array(&self, name: &str) -> &Element {
            self.children
                .iter()
                .find(|c| c.name == "DataArray" && c.attr("Name") == Some(name))
                .unwrap_or_else(|| panic!("no DataArray {name} in <{}>", self.name))
        }
    }

    fn unescape(s: &str) -> String {
        assert!(!s.contains('<'), "raw '<' in {s:?}");
        let out = s
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&quot;", "\"")
            .replace("&apos;", "'");
        assert!(
            !out.replace("&amp;", "").contains('&'),
            "unknown entity in {s:?}"
        );
        out.replace("&amp;", "&")
    }

    /// Parses a whole document: an optional `<?xml ...?>` declaration, then exactly one root
    /// element. Panics on anything malformed (unbalanced tags, unquoted attributes, trailing
    /// junk), which is what "well formed" means for these tests.
    fn parse_xml(doc: &str) -> Element {
        let mut rest = doc;
        if let Some(r) = rest.strip_prefix("<?xml") {
            let end = r.find("?>").expect("unterminated declaration");
            rest = &r[end + 2..];
        }
        let (root, tail) = parse_element(rest.trim_start());
        assert!(
            tail.trim().is_empty(),
            "junk after the root element: {tail:?}"
        );
        root
    }

    fn parse_element(s: &str) -> (Element, &str) {
        let s = s.strip_prefix('<').expect("expected '<'");
        let name_end = s
            .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
            .expect("unterminated tag");
        let name = s[..name_end].to_string();
        assert!(!name.is_empty() && name.chars().all(|c| c.is_alphanumeric()));
        let mut rest = &s[name_end..];
        let mut attrs = Vec::new();
        loop {
            rest = rest.trim_start();
            if let Some(r) = rest.strip_prefix("/>") {
                let e = Element {
                    name,
                    attrs,
                    children: vec![],
                    text: String::new(),
                };
                return (e, r);
            }
            if let Some(r) = rest.strip_prefix('>') {
                rest = r;
                break;
            }
            let eq = rest.find('=').expect("attribute without '='");
            let key = rest[..eq].trim().to_string();
            assert!(!key.is_empty() && key.chars().all(|c| c.is_alphanumeric() || c == '_'));
            assert!(
                attrs.iter().all(|(k, _)| *k != key),
                "attribute {key} twice"
            );
            let r = rest[eq + 1..]
                .strip_prefix('"')
                .expect("unquoted attribute");
            let close = r.find('"').expect("unterminated attribute");
            attrs.push((key, unescape(&r[..close])));
            rest = &r[close + 1..];
        }
        let mut children = Vec::new();
        let mut text = String::new();
        loop {
            let lt = rest.find('<').expect("unterminated element");
            text.push_str(&unescape(&rest[..lt]));
            rest = &rest[lt..];
            if let Some(r) = rest.strip_prefix("</") {
                let r = r
                    .strip_prefix(name.as_str())
                    .expect("mismatched closing tag");
                let r = r.trim_start().strip_prefix('>').expect("bad closing tag");
                let e = Element {
                    name,
                    attrs,
                    children,
                    text,
                };
                return (e, r);
            }
            let (child, r) = parse_element(rest);
            children.push(child);
            rest = r;
        }
    }

    /// Decodes a DataArray's content into f64 (all our types convert exactly), checking the
    /// declared type's byte size and, in binary, the UInt64 byte-count header.
    fn decode(array: &Element) -> Vec<f64> {
        let ty = array.attr("type").unwrap();
        match array.attr("format").unwrap() {
            "ascii" => array
                .text
                .split_whitespace()
                .map(|t| match t {
                    "NaN" => f64::NAN,
                    _ => t.parse::<f64>().unwrap(),
                })
                .collect(),
            "binary" => {
                let raw = base64_decode(array.text.trim());
                let (header, data) = raw.split_at(8);
                assert_eq!(
                    u64::from_le_bytes(header.try_into().unwrap()) as usize,
                    data.len()
                );
                match ty {
                    "Float64" => data
                        .chunks_exact(8)
                        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
                        .collect(),
                    "Int64" => data
                        .chunks_exact(8)
                        .map(|b| i64::from_le_bytes(b.try_into().unwrap()) as f64)
                        .collect(),
                    "Int32" => data
                        .chunks_exact(4)
                        .map(|b| i32::from_le_bytes(b.try_into().unwrap()) as f64)
                        .collect(),
                    "UInt8" => data.iter().map(|&b| b as f64).collect(),
                    other => panic!("unexpected type {other}"),
                }
            }
            other => panic!("unexpected format {other}"),
        }
    }

    fn scratch_dir(test: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("vtk_rs_{}_{test}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    // ---- meshes ------------------------------------------------------------------------------

    /// Two Quad4 cells side by side on a 3 x 2 grid of points.
    struct TwoQuads {
        points: Vec<[f64; 3]>,
        connectivity: Vec<usize>,
        displacement: Vec<f64>,
        pressure: Vec<f64>,
        stress: Vec<f64>,
        rank: Vec<i32>,
    }

    fn two_quads() -> TwoQuads {
        TwoQuads {
            points: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
                [2.0, 1.0, 0.0],
            ],
            connectivity: vec![0, 1, 4, 3, 1, 2, 5, 4],
            displacement: vec![
                0.0,
                0.0,
                0.1,
                -0.2,
                1e-300,
                3.5,
                -0.0,
                7.25,
                1.0 / 3.0,
                2e22,
                -5.5,
                f64::MAX,
            ],
            pressure: vec![1.0, 2.0, 3.0, 4.0, 5.0, std::f64::consts::PI],
            stress: vec![1.0, 2.0, 3.0, -4.0, -5.0, -6.0],
            rank: vec![0, -7],
        }
    }

    fn piece(m: &TwoQuads) -> Piece<'_> {
        Piece {
            points: &m.points,
            kind: CellKind::Quad4,
            connectivity: &m.connectivity,
            point_data: vec![
                DataArray {
                    name: "u",
                    components: 2,
                    values: &m.displacement,
                },
                DataArray {
                    name: "p & <q>",
                    components: 1,
                    values: &m.pressure,
                },
            ],
            cell_data: vec![DataArray {
                name: "stress",
                components: 3,
                values: &m.stress,
            }],
            cell_int_data: vec![IntArray {
                name: "rank",
                values: &m.rank,
            }],
        }
    }

    /// NumberOfComponents is written only above its default 1.
    fn components_attr(components: usize) -> Option<String> {
        (components > 1).then(|| components.to_string())
    }

    fn check_round_trip(text: &str, p: &Piece, encoding: Encoding) {
        let root = parse_xml(text);
        assert_eq!(root.name, "VTKFile");
        assert_eq!(root.attr("type"), Some("UnstructuredGrid"));
        assert_eq!(root.attr("byte_order"), Some("LittleEndian"));
        assert_eq!(root.attr("header_type"), Some("UInt64"));
        let piece_el = root.child("UnstructuredGrid").child("Piece");
        let n_cells = p.n_cells();
        assert_eq!(
            piece_el.attr("NumberOfPoints"),
            Some(p.points.len().to_string().as_str())
        );
        assert_eq!(
            piece_el.attr("NumberOfCells"),
            Some(n_cells.to_string().as_str())
        );
        let format = match encoding {
            Encoding::Binary => "binary",
            Encoding::Ascii => "ascii",
        };

        let points = piece_el.child("Points").child("DataArray");
        assert_eq!(points.attr("type"), Some("Float64"));
        assert_eq!(points.attr("NumberOfComponents"), Some("3"));
        assert_eq!(points.attr("format"), Some(format));
        assert_eq!(decode(points), p.points.as_flattened());

        let cells = piece_el.child("Cells");
        let conn = cells.named_array("connectivity");
        assert_eq!(conn.attr("type"), Some("Int64"));
        assert_eq!(conn.attr("NumberOfComponents"), None);
        let expected: Vec<f64> = p.connectivity.iter().map(|&i| i as f64).collect();
        assert_eq!(decode(conn), expected);
        let offsets = cells.named_array("offsets");
        assert_eq!(offsets.attr("type"), Some("Int64"));
        let npc = p.kind.nodes_per_cell();
        let expected: Vec<f64> = (1..=n_cells).map(|c| (c * npc) as f64).collect();
        assert_eq!(decode(offsets), expected);
        let types = cells.named_array("types");
        assert_eq!(types.attr("type"), Some("UInt8"));
        assert_eq!(decode(types), vec![p.kind.vtk_type() as f64; n_cells]);

        for a in &p.point_data {
            let el = piece_el.child("PointData").named_array(a.name);
            assert_eq!(el.attr("type"), Some("Float64"));
            assert_eq!(
                el.attr("NumberOfComponents"),
                components_attr(a.components).as_deref()
            );
            let got = decode(el);
            // Compare bits, so -0.0 and every last digit count.
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(a.values), "point array {}", a.name);
        }
        for a in &p.cell_data {
            let el = piece_el.child("CellData").named_array(a.name);
            assert_eq!(el.attr("type"), Some("Float64"));
            assert_eq!(
                el.attr("NumberOfComponents"),
                components_attr(a.components).as_deref()
            );
            assert_eq!(decode(el), a.values, "cell array {}", a.name);
        }
        for a in &p.cell_int_data {
            let el = piece_el.child("CellData").named_array(a.name);
            assert_eq!(el.attr("type"), Some("Int32"));
            let expected: Vec<f64> = a.values.iter().map(|&v| v as f64).collect();
            assert_eq!(decode(el), expected, "int cell array {}", a.name);
        }
    }

    #[test]
    fn quad4_round_trip_binary_and_ascii() {
        let m = two_quads();
        let p = piece(&m);
        for encoding in [Encoding::Binary, Encoding::Ascii] {
            let text = vtu_contents(&p, encoding).unwrap();
            check_round_trip(&text, &p, encoding);
        }
        // The awkward name is escaped in the file and comes back intact.
        let text = vtu_contents(&p, Encoding::Binary).unwrap();
        assert!(text.contains("Name=\"p &amp; &lt;q&gt;\""));
    }

    #[test]
    fn binary_layout_is_exact() {
        // One cell, no data: check the exact base64 of the header and payload.
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let p = Piece {
            points: &points,
            kind: CellKind::Quad4,
            connectivity: &[0, 1, 2, 3],
            point_data: vec![],
            cell_data: vec![],
            cell_int_data: vec![],
        };
        let text = vtu_contents(&p, Encoding::Binary).unwrap();
        // types: header 1u64 then byte 9.
        let types = base64(&[1, 0, 0, 0, 0, 0, 0, 0, 9]);
        assert_eq!(types, "AQAAAAAAAAAJ");
        assert!(text.contains(&format!(
            "<DataArray type=\"UInt8\" Name=\"types\" format=\"binary\">\n          {types}\n"
        )));
        // offsets: header 8u64 then 4i64.
        let mut offsets = 8u64.to_le_bytes().to_vec();
        offsets.extend_from_slice(&4i64.to_le_bytes());
        assert!(text.contains(&base64(&offsets)));
        assert!(!text.contains("<PointData>") && !text.contains("<CellData>"));
    }

    #[test]
    fn ascii_text_is_readable() {
        let m = two_quads();
        let p = piece(&m);
        let text = vtu_contents(&p, Encoding::Ascii).unwrap();
        assert!(text.contains("          0 1 4 3\n          1 2 5 4\n"));
        assert!(text.contains("          0.1 -0.2\n          1e-300 3.5\n"));
        assert!(text.contains("          4 8\n"));
        assert!(text.contains("          0 -7\n"));
    }

    #[test]
    fn quad9_round_trip_and_file() {
        // One biquadratic cell on [0,2]x[0,2], VTK node order: corners, edge midpoints, centre.
        let points = [
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 2.0, 0.0],
            [0.0, 2.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [1.0, 2.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let phi: Vec<f64> = points.iter().map(|p| p[0] * p[0] - 0.5 * p[1]).collect();
        let p = Piece {
            points: &points,
            kind: CellKind::Quad9,
            connectivity: &[0, 1, 2, 3, 4, 5, 6, 7, 8],
            point_data: vec![DataArray {
                name: "phi",
                components: 1,
                values: &phi,
            }],
            cell_data: vec![DataArray {
                name: "area",
                components: 1,
                values: &[4.0],
            }],
            cell_int_data: vec![IntArray {
                name: "rank",
                values: &[3],
            }],
        };
        let dir = scratch_dir("quad9");
        for encoding in [Encoding::Binary, Encoding::Ascii] {
            let path = dir.join(format!("q9_{encoding:?}.vtu"));
            write_vtu_with(&path, &p, encoding).unwrap();
            let text = fs::read_to_string(&path).unwrap();
            assert_eq!(text, vtu_contents(&p, encoding).unwrap());
            check_round_trip(&text, &p, encoding);
        }
        write_vtu(&dir.join("default.vtu"), &p).unwrap();
        assert!(fs::read_to_string(dir.join("default.vtu"))
            .unwrap()
            .contains("format=\"binary\""));
        fs::remove_dir_all(&dir).unwrap();
    }

    // ---- 3-D cells and the map from our tensor order -----------------------------------------

    /// Each VTK cell's nodes at VTK's parametric coordinates, in VTK's node order, copied from
    /// the `GetParametricCoords` tables of vtkQuad, vtkBiQuadraticQuad, vtkHexahedron and
    /// vtkTriQuadraticHexahedron (VTK's Common/DataModel sources). This is the independent
    /// statement of the node orders: `tensor_to_vtk` is written from VTK's edge and face
    /// tables instead, and meshio (which keeps VTK's order for these cells) reads files back.
    const QUAD4_PCOORDS: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    const QUAD9_PCOORDS: [[f64; 3]; 9] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.5, 0.0, 0.0],
        [1.0, 0.5, 0.0],
        [0.5, 1.0, 0.0],
        [0.0, 0.5, 0.0],
        [0.5, 0.5, 0.0],
    ];
    const HEX8_PCOORDS: [[f64; 3]; 8] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    const HEX27_PCOORDS: [[f64; 3]; 27] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
        [0.5, 0.0, 0.0],
        [1.0, 0.5, 0.0],
        [0.5, 1.0, 0.0],
        [0.0, 0.5, 0.0],
        [0.5, 0.0, 1.0],
        [1.0, 0.5, 1.0],
        [0.5, 1.0, 1.0],
        [0.0, 0.5, 1.0],
        [0.0, 0.0, 0.5],
        [1.0, 0.0, 0.5],
        [1.0, 1.0, 0.5],
        [0.0, 1.0, 0.5],
        [0.0, 0.5, 0.5],
        [1.0, 0.5, 0.5],
        [0.5, 0.0, 0.5],
        [0.5, 1.0, 0.5],
        [0.5, 0.5, 0.0],
        [0.5, 0.5, 1.0],
        [0.5, 0.5, 0.5],
    ];

    fn reference_coords(kind: CellKind) -> &'static [[f64; 3]] {
        match kind {
            CellKind::Quad4 => &QUAD4_PCOORDS,
            CellKind::Quad9 => &QUAD9_PCOORDS,
            CellKind::Hex8 => &HEX8_PCOORDS,
            CellKind::Hex27 => &HEX27_PCOORDS,
        }
    }

    /// Every element the solver has, as (dim, order).
    const ELEMENTS: [(usize, usize); 4] = [(2, 1), (2, 2), (3, 1), (3, 2)];

    /// The nodes of the unit cell in our tensor order: node (a, b, c) at (a, b, c) / order.
    fn tensor_nodes(dim: usize, order: usize) -> Vec<[f64; 3]> {
        let m = order + 1;
        let n = m.pow(dim as u32);
        let h = |i: usize| i as f64 / order as f64;
        (0..n)
            .map(|i| [h(i % m), h(i / m % m), h(i / (m * m))])
            .collect()
    }

    #[test]
    fn tensor_to_vtk_is_a_permutation_and_keeps_the_2d_orders() {
        for (dim, order) in ELEMENTS {
            let kind = cell_kind(dim, order);
            let map = tensor_to_vtk(dim, order);
            assert_eq!(map.len(), (order + 1).pow(dim as u32), "{kind:?}");
            assert_eq!(map.len(), kind.nodes_per_cell(), "{kind:?}");
            let mut sorted = map.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..map.len()).collect::<Vec<_>>(), "{kind:?}");
        }
        // The orders src/output/fields.rs has always written for 2-D meshes.
        assert_eq!(tensor_to_vtk(2, 1), [0, 1, 3, 2]);
        assert_eq!(tensor_to_vtk(2, 2), [0, 2, 8, 6, 1, 5, 7, 3, 4]);
        let kinds: Vec<(CellKind, u8)> = ELEMENTS
            .iter()
            .map(|&(dim, order)| cell_kind(dim, order))
            .map(|k| (k, k.vtk_type()))
            .collect();
        assert_eq!(
            kinds,
            [
                (CellKind::Quad4, 9),
                (CellKind::Quad9, 28),
                (CellKind::Hex8, 12),
                (CellKind::Hex27, 29)
            ]
        );
    }

    #[test]
    #[should_panic(expected = "no VTK cell for a 3-D element of order 3")]
    fn cell_kind_rejects_other_elements() {
        cell_kind(3, 3);
    }

    #[test]
    fn tensor_to_vtk_puts_nodes_at_vtk_reference_coordinates() {
        for (dim, order) in ELEMENTS {
            let kind = cell_kind(dim, order);
            let nodes = tensor_nodes(dim, order);
            let in_vtk_order: Vec<[f64; 3]> = tensor_to_vtk(dim, order)
                .iter()
                .map(|&k| nodes[k])
                .collect();
            assert_eq!(in_vtk_order, reference_coords(kind), "{kind:?}");
        }
    }

    #[test]
    fn hex8_and_hex27_round_trip_and_file() {
        let dir = scratch_dir("hex");
        for order in [1, 2] {
            // One cell on the box [1,3] x [-1,0] x [0,1/2], its points in our tensor order (as
            // the solver numbers nodes) and the connectivity taking them in VTK's order.
            let points: Vec<[f64; 3]> = tensor_nodes(3, order)
                .iter()
                .map(|r| [1.0 + 2.0 * r[0], r[1] - 1.0, 0.5 * r[2]])
                .collect();
            let connectivity = tensor_to_vtk(3, order);
            let phi: Vec<f64> = points.iter().map(|x| x[0] * x[1] - x[2] / 3.0).collect();
            let velocity: Vec<f64> = points
                .iter()
                .flat_map(|x| [x[2], -x[0], 0.1 * x[1]])
                .collect();
            let p = Piece {
                points: &points,
                kind: cell_kind(3, order),
                connectivity: &connectivity,
                point_data: vec![
                    DataArray {
                        name: "phi",
                        components: 1,
                        values: &phi,
                    },
                    DataArray {
                        name: "velocity",
                        components: 3,
                        values: &velocity,
                    },
                ],
                cell_data: vec![DataArray {
                    name: "volume",
                    components: 1,
                    values: &[1.0],
                }],
                cell_int_data: vec![IntArray {
                    name: "rank",
                    values: &[1],
                }],
            };
            for encoding in [Encoding::Binary, Encoding::Ascii] {
                let path = dir.join(format!("{:?}_{encoding:?}.vtu", p.kind));
                write_vtu_with(&path, &p, encoding).unwrap();
                let text = fs::read_to_string(&path).unwrap();
                assert_eq!(text, vtu_contents(&p, encoding).unwrap());
                check_round_trip(&text, &p, encoding);
            }
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    /// Whether `python3` can import meshio; prints why not, for a test that then skips.
    fn meshio_available() -> bool {
        let ok = Command::new("python3")
            .args(["-c", "import meshio"])
            .output()
            .is_ok_and(|o| o.status.success());
        if !ok {
            println!(
                "note: skipping the meshio read-back, python3 cannot import meshio \
                 (scripts/install-deps installs it)"
            );
        }
        ok
    }

    /// Prints what meshio read from the file `sys.argv[1]`: the point count, then per cell
    /// block its type and cell count followed by each cell's points, one `x y z` line per node
    /// in the cell's order (`repr` of a float parses back to the same f64).
    const MESHIO_DUMP: &str = r#"
import sys, meshio
m = meshio.read(sys.argv[1])
print(len(m.points))
for block in m.cells:
    print(block.type, len(block.data))
    for cell in block.data:
        for k in cell:
            print(" ".join(repr(float(x)) for x in m.points[k]))
"#;

    #[test]
    fn meshio_reads_hex_cells_in_vtk_order() {
        if !meshio_available() {
            return;
        }
        let dir = scratch_dir("meshio_hex");
        for (order, meshio_type) in [(2, "hexahedron27"), (1, "hexahedron")] {
            // The unit cell with its points in our tensor order: taken through the cell's
            // connectivity, meshio must find them at VTK's reference coordinates.
            let points = tensor_nodes(3, order);
            let connectivity = tensor_to_vtk(3, order);
            let p = Piece {
                points: &points,
                kind: cell_kind(3, order),
                connectivity: &connectivity,
                point_data: vec![],
                cell_data: vec![],
                cell_int_data: vec![],
            };
            for encoding in [Encoding::Binary, Encoding::Ascii] {
                let path = dir.join(format!("{meshio_type}_{encoding:?}.vtu"));
                write_vtu_with(&path, &p, encoding).unwrap();
                let o = Command::new("python3")
                    .args(["-c", MESHIO_DUMP])
                    .arg(&path)
                    .output()
                    .expect("python3 ran a moment ago");
                assert!(
                    o.status.success(),
                    "meshio could not read {}: {}",
                    path.display(),
                    String::from_utf8_lossy(&o.stderr)
                );
                let out = String::from_utf8(o.stdout).unwrap();
                let mut lines = out.lines();
                assert_eq!(lines.next(), Some(points.len().to_string().as_str()));
                assert_eq!(lines.next(), Some(format!("{meshio_type} 1").as_str()));
                let got: Vec<[f64; 3]> = lines
                    .map(|l| {
                        let x: Vec<f64> = l.split(' ').map(|t| t.parse().unwrap()).collect();
                        x.try_into().unwrap()
                    })
                    .collect();
                assert_eq!(got, reference_coords(p.kind), "{meshio_type} {encoding:?}");
            }
        }
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn empty_mesh_is_valid() {
        let p = Piece {
            points: &[],
            kind: CellKind::Quad9,
            connectivity: &[],
            point_data: vec![DataArray {
                name: "u",
                components: 2,
                values: &[],
            }],
            cell_data: vec![],
            cell_int_data: vec![],
        };
        for encoding in [Encoding::Binary, Encoding::Ascii] {
            let text = vtu_contents(&p, encoding).unwrap();
            check_round_trip(&text, &p, encoding);
        }
    }

    fn expect_invalid(result: io::Result<String>, message: &str) {
        let e = result.expect_err("expected an error");
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert_eq!(e.to_string(), message);
    }

    #[test]
    fn length_mismatches_are_rejected() {
        let m = two_quads();
        let mut p = piece(&m);
        p.point_data[0].values = &m.displacement[..11];
        expect_invalid(
            vtu_contents(&p, Encoding::Binary),
            "point data array 'u' has 11 values, expected 2 components * 6 points = 12",
        );

        let mut p = piece(&m);
        p.cell_data[0].components = 2;
        expect_invalid(
            vtu_contents(&p, Encoding::Binary),
            "cell data array 'stress' has 6 values, expected 2 components * 2 cells = 4",
        );

        let mut p = piece(&m);
        p.cell_int_data[0].values = &[1, 2, 3];
        expect_invalid(
            vtu_contents(&p, Encoding::Ascii),
            "integer cell data array 'rank' has 3 values, expected 1 components * 2 cells = 2",
        );

        let mut p = piece(&m);
        p.point_data[1].components = 0;
        expect_invalid(
            vtu_contents(&p, Encoding::Binary),
            "point data array 'p & <q>' has 0 components; it needs at least 1",
        );

        let mut p = piece(&m);
        p.connectivity = &m.connectivity[..7];
        expect_invalid(
            vtu_contents(&p, Encoding::Binary),
            "connectivity has 7 entries, which is not a multiple of 4 (Quad4 nodes per cell)",
        );

        let bad = [0, 1, 4, 3, 1, 2, 6, 4];
        let mut p = piece(&m);
        p.connectivity = &bad;
        expect_invalid(
            vtu_contents(&p, Encoding::Binary),
            "connectivity entry 6 (cell 1, local node 2) is 6, out of range for 6 points",
        );

        let mut p = piece(&m);
        p.cell_int_data[0].name = "stress";
        expect_invalid(
            vtu_contents(&p, Encoding::Binary),
            "cell data array name 'stress' is used twice",
        );

        let mut p = piece(&m);
        p.point_data[0].name = "";
        expect_invalid(
            vtu_contents(&p, Encoding::Binary),
            "point data array with an empty name",
        );

        // Nothing is written when the input is invalid.
        let dir = scratch_dir("invalid");
        let path = dir.join("bad.vtu");
        let mut p = piece(&m);
        p.cell_data[0].values = &[];
        let e = write_vtu(&path, &p).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 0);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn pvtu_declares_arrays_and_pieces() {
        let pieces = vec![
            "step_0001/rank_0.vtu".to_string(),
            "step_0001/rank_1.vtu".to_string(),
        ];
        let text =
            pvtu_contents(&pieces, &[("u", 2), ("p", 1)], &[("stress", 3)], &["rank"]).unwrap();
        let root = parse_xml(&text);
        assert_eq!(root.attr("type"), Some("PUnstructuredGrid"));
        assert_eq!(root.attr("header_type"), Some("UInt64"));
        let grid = root.child("PUnstructuredGrid");
        assert_eq!(grid.attr("GhostLevel"), Some("0"));
        let decl = |el: &Element| -> Vec<(String, String, String)> {
            el.children
                .iter()
                .map(|c| {
                    assert_eq!(c.name, "PDataArray");
                    let a = |k| c.attr(k).unwrap_or("-").to_string();
                    (a("Name"), a("type"), a("NumberOfComponents"))
                })
                .collect()
        };
        let s = |a: &str, b: &str, c: &str| (a.to_string(), b.to_string(), c.to_string());
        assert_eq!(
            decl(grid.child("PPointData")),
            vec![s("u", "Float64", "2"), s("p", "Float64", "-")]
        );
        assert_eq!(
            decl(grid.child("PCellData")),
            vec![s("stress", "Float64", "3"), s("rank", "Int32", "-")]
        );
        assert_eq!(decl(grid.child("PPoints")), vec![s("-", "Float64", "3")]);
        let sources: Vec<&str> = grid
            .children
            .iter()
            .filter(|c| c.name == "Piece")
            .map(|c| c.attr("Source").unwrap())
            .collect();
        assert_eq!(sources, ["step_0001/rank_0.vtu", "step_0001/rank_1.vtu"]);

        expect_invalid(
            pvtu_contents(&[], &[], &[], &[]),
            "a .pvtu needs at least one piece",
        );
        expect_invalid(
            pvtu_contents(&pieces, &[("u", 0)], &[], &[]),
            "point data array 'u' has 0 components; it needs at least 1",
        );
        expect_invalid(
            pvtu_contents(&pieces, &[], &[("rank", 1)], &["rank"]),
            "cell data array name 'rank' is used twice",
        );
    }

    #[test]
    fn pvd_lists_times_and_files() {
        let entries = vec![
            (0.0, "out_0.pvtu".to_string()),
            (0.1, "out_1.pvtu".to_string()),
            (1e-7, "a\"b.vtu".to_string()),
        ];
        let text = pvd_contents(&entries).unwrap();
        let root = parse_xml(&text);
        assert_eq!(root.attr("type"), Some("Collection"));
        let sets: Vec<(f64, &str)> = root
            .child("Collection")
            .children
            .iter()
            .map(|c| {
                assert_eq!(c.name, "DataSet");
                assert_eq!(c.attr("part"), Some("0"));
                (
                    c.attr("timestep").unwrap().parse().unwrap(),
                    c.attr("file").unwrap(),
                )
            })
            .collect();
        assert_eq!(
            sets,
            vec![(0.0, "out_0.pvtu"), (0.1, "out_1.pvtu"), (1e-7, "a\"b.vtu")]
        );
        assert!(text.contains("timestep=\"1e-7\""));
        expect_invalid(
            pvd_contents(&[(f64::NAN, "x.vtu".to_string())]),
            "time NaN of 'x.vtu' is not finite",
        );
    }

    #[test]
    fn write_all_kinds_of_file() {
        // Writes the pieces, pvtu and pvd through the public functions and checks them on disk.
        let dir = scratch_dir("all");
        let m = two_quads();
        let p = piece(&m);
        fs::create_dir(dir.join("s1")).unwrap();
        write_vtu(&dir.join("s1/r0.vtu"), &p).unwrap();
        write_vtu_with(&dir.join("s1/r1.vtu"), &p, Encoding::Ascii).unwrap();
        let pieces = vec!["s1/r0.vtu".to_string(), "s1/r1.vtu".to_string()];
        write_pvtu(
            &dir.join("s1.pvtu"),
            &pieces,
            &[("u", 2)],
            &[("stress", 3)],
            &["rank"],
        )
        .unwrap();
        write_pvd(&dir.join("run.pvd"), &[(0.5, "s1.pvtu".to_string())]).unwrap();
        for name in ["s1/r0.vtu", "s1/r1.vtu", "s1.pvtu", "run.pvd"] {
            parse_xml(&fs::read_to_string(dir.join(name)).unwrap());
        }
        let pvd = fs::read_to_string(dir.join("run.pvd")).unwrap();
        assert!(pvd.contains("<DataSet timestep=\"0.5\" group=\"\" part=\"0\" file=\"s1.pvtu\"/>"));
        fs::remove_dir_all(&dir).unwrap();
    }
}
