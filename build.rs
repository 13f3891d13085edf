//! Generates Rust bindings to Debian's PETSc (3.18) with bindgen.
//!
//! Why it is done this way (see shared NOTES):
//! - pkg-config `petsc` gives the PETSc include path and `-lpetsc_real`, but not
//!   the directory of `mpi.h`; that comes from `ompi-c`, probed without emitting
//!   link flags (rsmpi links MPI itself).
//! - MPI types are blocklisted so that the bindings use rsmpi's (`mpi::ffi`),
//!   which lets a communicator from rsmpi go straight into PETSc calls.

use std::env;
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=src/petsc/wrapper.h");
    println!("cargo:rerun-if-changed=build.rs");

    let petsc = pkg_config::Config::new()
        .atleast_version("3.18")
        .probe("petsc")
        .unwrap_or_else(|e| {
            panic!(
                "PETSc was not found by pkg-config ({e}).\n\
                 Install it with: apt-get install -y petsc-dev libclang-dev pkg-config\n\
                 (scripts/install-deps does this)"
            )
        });
    let ompi = pkg_config::Config::new()
        .cargo_metadata(false)
        .probe("ompi-c")
        .unwrap_or_else(|e| panic!("OpenMPI's ompi-c was not found by pkg-config ({e})"));

    let mut builder = bindgen::Builder::default()
        .header("src/petsc/wrapper.h")
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .allowlist_function("(Petsc|Vec|Mat|KSP|PC|SNES|TS|IS|ISLocalToGlobalMapping|VecScatter|MatNullSpace|PetscViewer|PetscOptions|PetscObject|PetscError|PetscLog).*")
        .allowlist_type("(Petsc|Vec|Mat|KSP|PC|SNES|TS|IS|InsertMode|ScatterMode|NormType|MatAssemblyType|MatOption|MatReuse|CopyMode|DM).*")
        .allowlist_var("(PETSC_|TS_|SNES_|KSP_|PC_|MAT_).*")
        // PETSc's own names of converged reasons (src/petsc/ts.rs)
        .allowlist_var("(TS|SNES|KSP)ConvergedReasons")
        .blocklist_item("MPI_.*")
        .blocklist_item("ompi_.*")
        .blocklist_type("MPI_.*")
        .blocklist_type("ompi_.*")
        .derive_default(true)
        .prepend_enum_name(false)
        .size_t_is_usize(true)
        .layout_tests(false)
        .generate_comments(false);
    for path in petsc.include_paths.iter().chain(ompi.include_paths.iter()) {
        builder = builder.clang_arg(format!("-I{}", path.display()));
    }
    let bindings = builder
        .generate()
        .expect("bindgen could not generate the PETSc bindings");
    let out = PathBuf::from(env::var("OUT_DIR").unwrap()).join("petsc_bindings.rs");
    bindings
        .write_to_file(&out)
        .expect("could not write the PETSc bindings");
}
