//! Field output: one VTK piece per rank per output step, a `.pvtu` index (on
//! more than one rank) and the `fields.pvd` time collection.
//!
//! Point data: `displacement` (3 components, z = 0 in 2D), `pressure`
//! (multilinear interpolation at Q2's edge, face and centre nodes), total
//! stresses `stress_xx`, `stress_yy` (the paper's sigma_22), `stress_xy`
//! (and in 3D `stress_zz`, `stress_yz`, `stress_xz`) averaged over the
//! elements around each node (through a node-wise PETSc vector, so nodes
//! on the boundary between ranks get the same value as on one rank); cell
//! data `rank`. Cells: quadrilaterals in 2D, hexahedra in 3D.

use std::path::{Path, PathBuf};

use crate::assembly::Simulation;
use crate::petsc::{self, Scatter, Vector};
use crate::physics::poroelastic;

use super::vtk::{self, CellKind, DataArray, IntArray, Piece};

/// The stress components written, as (name, index in `poroelastic::Tensor6`):
/// the plane's three in 2D, all six in 3D.
fn stress_fields(dim: usize) -> &'static [(&'static str, usize)] {
    const ALL: [(&str, usize); 6] = [
        ("stress_xx", 0),
        ("stress_yy", 1),
        ("stress_xy", 3),
        ("stress_zz", 2),
        ("stress_yz", 4),
        ("stress_xz", 5),
    ];
    if dim == 3 {
        &ALL
    } else {
        &ALL[..3]
    }
}

pub struct FieldWriter {
    dir: PathBuf,
    rank: usize,
    size: usize,
    /// Mesh nodes of this rank's piece, sorted; the piece's point i is nodes[i].
    nodes: Vec<usize>,
    connectivity: Vec<usize>,
    kind: CellKind,
    /// Per node: the stress components of `stress_fields`, then the count
    /// of elements that contributed.
    slots: usize,
    dim: usize,
    stress: Vector,
    stress_scatter: Scatter,
    entries: Vec<(f64, String)>,
    /// ∫ N dΓ of each top-surface node (contact pressure = λ / weight).
    surface_weight: crate::assembly::SurfaceWeights,
    /// The step whose pieces are written but not yet indexed.
    pending: Option<(f64, String)>,
}

impl FieldWriter {
    pub fn new(out: &Path, sim: &Simulation) -> Result<FieldWriter, Box<dyn std::error::Error>> {
        let disc = &sim.disc;
        // created by the driver (rank 0), so that a failure to create it is
        // agreed on before any rank goes on
        let dir = out.join("fields");
        let (e0, e1) = disc.dofs.elements;
        let mut all = Vec::new();
        let mut en = Vec::new();
        for e in e0..e1 {
            disc.mesh.element_nodes(e, &mut en);
            all.extend_from_slice(&en);
        }
        let mut nodes = all.clone();
        nodes.sort_unstable();
        nodes.dedup();
        let order = vtk::tensor_to_vtk(disc.mesh.dim, disc.mesh.order);
        let mut connectivity = Vec::with_capacity(all.len());
        for e in 0..(e1 - e0) {
            let cell = &all[e * disc.re.n_u..(e + 1) * disc.re.n_u];
            for &k in &order {
                connectivity.push(nodes.binary_search(&cell[k]).unwrap());
            }
        }
        let kind = vtk::cell_kind(disc.mesh.dim, disc.mesh.order);
        let slots = stress_fields(disc.mesh.dim).len() + 1;
        let stress = Vector::new_mpi(petsc::comm_world(), slots * disc.dofs.n_owned_nodes())?;
        let idx: Vec<i32> = nodes
            .iter()
            .flat_map(|&n| {
                (0..slots).map(move |s| (slots as i32) * disc.dofs.node_global[n] + s as i32)
            })
            .collect();
        let stress_scatter = Scatter::new(&stress, &idx)?;
        Ok(FieldWriter {
            dir,
            rank: disc.dofs.rank,
            size: disc.dofs.size,
            nodes,
            connectivity,
            kind,
            slots,
            dim: disc.mesh.dim,
            stress,
            stress_scatter,
            entries: Vec::new(),
            pending: None,
            surface_weight: disc.surface_weights(),
        })
    }

    /// The entries of fields.pvd so far (for a checkpoint).
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Continue the time collection of an interrupted run.
    pub fn resume(&mut self, entries: Vec<(f64, String)>) {
        self.entries = entries;
    }

    /// Write the fields of state `u` at `time` as output number `index`.
    pub fn write_pieces(&mut self, index: usize, time: f64, sim: &mut Simulation, u: &Vector) -> Result<(), Box<dyn std::error::Error>> {
        let values = sim.gather(u)?;
        let disc = &sim.disc;
        let n = self.nodes.len();
        let mut points = Vec::with_capacity(n);
        let mut disp = vec![0.0; 3 * n];
        let mut pressure = vec![0.0; n];
        for &node in &self.nodes {
            points.push(disc.mesh.node_coords(node));
        }
        // Local displacements and pressures element by element; stresses
        // summed into the node-wise vector.
        let (e0, e1) = disc.dofs.elements;
        let nloc = disc.n_loc;
        let (nu, dim, slots) = (disc.re.n_u, disc.re.dim, self.slots);
        let components = stress_fields(dim);
        let mut local = vec![0.0; nloc];
        let mut en = Vec::new();
        let mut s_idx = Vec::with_capacity((e1 - e0) * nu * slots);
        let mut s_val = Vec::with_capacity((e1 - e0) * nu * slots);
        for k in 0..(e1 - e0) {
            let e = e0 + k;
            disc.physical_values(k, &values, &mut local);
            disc.mesh.element_nodes(e, &mut en);
            let (_, h) = disc.mesh.element_box(e);
            let p = if disc.with_pressure {
                &local[dim * nu..]
            } else {
                &[][..]
            };
            for (a, &node) in en.iter().enumerate() {
                let i = self.nodes.binary_search(&node).unwrap();
                disp[3 * i..3 * i + dim].copy_from_slice(&local[dim * a..dim * (a + 1)]);
                let xi = disc.re.u_node_ref(a);
                pressure[i] = poroelastic::pressure_at(&xi[..dim], p);
                let s = poroelastic::total_stress(
                    &disc.re,
                    &h[..dim],
                    &disc.constants,
                    &xi[..dim],
                    &local[..dim * nu],
                    p,
                );
                let g = slots as i32 * disc.dofs.node_global[node];
                s_idx.extend((0..slots as i32).map(|c| g + c));
                s_val.extend(components.iter().map(|&(_, c)| s[c]));
                s_val.push(1.0);
            }
        }
        self.stress.set_all(0.0)?;
        self.stress.set_values(&s_idx, &s_val, true)?;
        self.stress.assemble()?;
        let averaged = self.stress_scatter.gather(&self.stress)?;
        let mut stresses = vec![vec![0.0; n]; components.len()];
        for i in 0..n {
            let c = averaged[slots * i + slots - 1].max(1.0);
            for (k, s) in stresses.iter_mut().enumerate() {
                s[i] = averaged[slots * i + k] / c;
            }
        }
        drop(averaged);
        // contact pressure λ/w at the surface nodes that carry multipliers
        let mut contact_pressure = vec![0.0; n];
        if disc.dofs.n_contact > 0 {
            for (i, &node) in self.nodes.iter().enumerate() {
                let g = disc.dofs.contact_dof[node];
                if g >= 0 {
                    let lambda = values[disc
                        .gathered
                        .binary_search(&g)
                        .expect("contact dof gathered")];
                    contact_pressure[i] = lambda / self.surface_weight.of(&disc.mesh, node);
                }
            }
        }
        let ranks = vec![self.rank as i32; e1 - e0];
        let piece = Piece {
            points: &points,
            kind: self.kind,
            connectivity: &self.connectivity,
            point_data: [
                DataArray {
                    name: "displacement",
                    components: 3,
                    values: &disp,
                },
                DataArray {
                    name: "pressure",
                    components: 1,
                    values: &pressure,
                },
            ]
            .into_iter()
            .chain(
                components
                    .iter()
                    .zip(&stresses)
                    .map(|(&(name, _), v)| DataArray {
                        name,
                        components: 1,
                        values: v,
                    }),
            )
            .chain([DataArray {
                name: "contact_pressure",
                components: 1,
                values: &contact_pressure,
            }])
            .collect(),
            cell_data: vec![],
            cell_int_data: vec![IntArray { name: "rank", values: &ranks }],
        };
        let stem = format!("step_{index:05}");
        let name = if self.size == 1 { format!("{stem}.vtu") } else { format!("{stem}_{}.vtu", self.rank) };
        vtk::write_vtu(&self.dir.join(&name), &piece)?;
        self.pending = Some((time, stem));
        Ok(())
    }

    /// The point arrays of a piece, (name, components), in its order.
    fn point_arrays(&self) -> Vec<(&'static str, usize)> {
        let stresses = stress_fields(self.dim);
        [("displacement", 3), ("pressure", 1)]
            .into_iter()
            .chain(stresses.iter().map(|&(name, _)| (name, 1)))
            .chain([("contact_pressure", 1)])
            .collect()
    }

    /// After every rank has written its piece (the driver puts a barrier in
    /// between): rank 0 writes the `.pvtu` index and the updated `fields.pvd`.
    pub fn write_index(&mut self, out: &Path) -> std::io::Result<()> {
        let Some((time, stem)) = self.pending.take() else {
            return Ok(());
        };
        let main_file = if self.size == 1 {
            format!("{stem}.vtu")
        } else {
            let pieces: Vec<String> = (0..self.size).map(|r| format!("{stem}_{r}.vtu")).collect();
            let pname = format!("{stem}.pvtu");
            if self.rank == 0 {
                vtk::write_pvtu(
                    &self.dir.join(&pname),
                    &pieces,
                    &self.point_arrays(),
                    &[],
                    &["rank"],
                )?;
            }
            pname
        };
        self.entries.push((time, format!("fields/{main_file}")));
        if self.rank == 0 {
            vtk::write_pvd(&out.join("fields.pvd"), &self.entries)?;
        }
        Ok(())
    }
}
