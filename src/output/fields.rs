//! Field output: one VTK piece per rank per output step, a `.pvtu` index (on
//! more than one rank) and the `fields.pvd` time collection.
//!
//! Point data: `displacement` (3 components, z = 0), `pressure` (bilinear
//! interpolation at Q2's edge and centre nodes), total stresses `stress_xx`,
//! `stress_yy` (the paper's sigma_22), `stress_xy` averaged over the elements
//! around each node (through a node-wise PETSc vector, so nodes on the
//! boundary between ranks get the same value as on one rank); cell data `rank`.

use std::path::{Path, PathBuf};

use crate::assembly::Simulation;
use crate::petsc::{self, Scatter, Vector};
use crate::physics::poroelastic;

use super::vtk::{self, CellKind, DataArray, IntArray, Piece};

/// Number of values per node in the stress-averaging vector: σxx, σyy, σxy, count.
const SLOTS: usize = 4;

pub struct FieldWriter {
    dir: PathBuf,
    rank: usize,
    size: usize,
    /// Mesh nodes of this rank's piece, sorted; the piece's point i is nodes[i].
    nodes: Vec<usize>,
    connectivity: Vec<usize>,
    kind: CellKind,
    stress: Vector,
    stress_scatter: Scatter,
    entries: Vec<(f64, String)>,
    /// ∫ N dΓ of each top-surface node column (contact pressure = λ / weight).
    surface_weight: Vec<f64>,
    /// The step whose pieces are written but not yet indexed.
    pending: Option<(f64, String)>,
}

/// VTK's node order of a cell from our tensor order (b*(o+1)+a).
fn vtk_order(order: usize) -> Vec<usize> {
    match order {
        1 => vec![0, 1, 3, 2],
        _ => vec![0, 2, 8, 6, 1, 5, 7, 3, 4],
    }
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
        let order = vtk_order(disc.mesh.order);
        let mut connectivity = Vec::with_capacity(all.len());
        for e in 0..(e1 - e0) {
            let cell = &all[e * disc.re.n_u..(e + 1) * disc.re.n_u];
            for &k in &order {
                connectivity.push(nodes.binary_search(&cell[k]).unwrap());
            }
        }
        let kind = if disc.mesh.order == 1 { CellKind::Quad4 } else { CellKind::Quad9 };
        let stress = Vector::new_mpi(petsc::comm_world(), SLOTS * disc.dofs.n_owned_nodes())?;
        let idx: Vec<i32> = nodes
            .iter()
            .flat_map(|&n| (0..SLOTS).map(move |s| (SLOTS as i32) * disc.dofs.node_global[n] + s as i32))
            .collect();
        let stress_scatter = Scatter::new(&stress, &idx)?;
        Ok(FieldWriter {
            dir,
            rank: disc.dofs.rank,
            size: disc.dofs.size,
            nodes,
            connectivity,
            kind,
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
            let [x, y] = disc.mesh.node_coords(node);
            points.push([x, y, 0.0]);
        }
        // Local displacements and pressures element by element; stresses
        // summed into the node-wise vector.
        let (e0, e1) = disc.dofs.elements;
        let nloc = disc.n_loc;
        let nu = disc.re.n_u;
        let mut local = vec![0.0; nloc];
        let mut en = Vec::new();
        let mut s_idx = Vec::with_capacity((e1 - e0) * nu * SLOTS);
        let mut s_val = Vec::with_capacity((e1 - e0) * nu * SLOTS);
        for k in 0..(e1 - e0) {
            let e = e0 + k;
            disc.physical_values(k, &values, &mut local);
            disc.mesh.element_nodes(e, &mut en);
            let (_, h) = disc.mesh.element_box(e);
            let p = if disc.with_pressure { &local[2 * nu..] } else { &[][..] };
            for (a, &node) in en.iter().enumerate() {
                let i = self.nodes.binary_search(&node).unwrap();
                disp[3 * i] = local[2 * a];
                disp[3 * i + 1] = local[2 * a + 1];
                let xi = disc.re.u_node_ref(a);
                pressure[i] = poroelastic::pressure_at(&xi[..2], p);
                let s = poroelastic::total_stress(&disc.re, &h, &disc.constants, &xi[..2], &local[..2 * nu], p);
                let g = SLOTS as i32 * disc.dofs.node_global[node];
                s_idx.extend_from_slice(&[g, g + 1, g + 2, g + 3]);
                s_val.extend_from_slice(&[s[0], s[1], s[3], 1.0]);
            }
        }
        self.stress.set_all(0.0)?;
        self.stress.set_values(&s_idx, &s_val, true)?;
        self.stress.assemble()?;
        let averaged = self.stress_scatter.gather(&self.stress)?;
        let mut sxx = vec![0.0; n];
        let mut syy = vec![0.0; n];
        let mut sxy = vec![0.0; n];
        for i in 0..n {
            let c = averaged[SLOTS * i + 3].max(1.0);
            sxx[i] = averaged[SLOTS * i] / c;
            syy[i] = averaged[SLOTS * i + 1] / c;
            sxy[i] = averaged[SLOTS * i + 2] / c;
        }
        drop(averaged);
        // contact pressure λ/w at the surface nodes that carry multipliers
        let mut contact_pressure = vec![0.0; n];
        if disc.dofs.n_contact > 0 {
            for (i, &node) in self.nodes.iter().enumerate() {
                let g = disc.dofs.contact_dof[node];
                if g >= 0 {
                    let lambda = values[disc.gathered.binary_search(&g).expect("contact dof gathered")];
                    contact_pressure[i] = lambda / self.surface_weight[disc.mesh.node_ij(node).0];
                }
            }
        }
        let ranks = vec![self.rank as i32; e1 - e0];
        let piece = Piece {
            points: &points,
            kind: self.kind,
            connectivity: &self.connectivity,
            point_data: vec![
                DataArray { name: "displacement", components: 3, values: &disp },
                DataArray { name: "pressure", components: 1, values: &pressure },
                DataArray { name: "stress_xx", components: 1, values: &sxx },
                DataArray { name: "stress_yy", components: 1, values: &syy },
                DataArray { name: "stress_xy", components: 1, values: &sxy },
                DataArray { name: "contact_pressure", components: 1, values: &contact_pressure },
            ],
            cell_data: vec![],
            cell_int_data: vec![IntArray { name: "rank", values: &ranks }],
        };
        let stem = format!("step_{index:05}");
        let name = if self.size == 1 { format!("{stem}.vtu") } else { format!("{stem}_{}.vtu", self.rank) };
        vtk::write_vtu(&self.dir.join(&name), &piece)?;
        self.pending = Some((time, stem));
        Ok(())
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
                    &[("displacement", 3), ("pressure", 1), ("stress_xx", 1), ("stress_yy", 1), ("stress_xy", 1), ("contact_pressure", 1)],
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
