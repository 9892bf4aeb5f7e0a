description: >-
  Issue 4, items 1-2 at N = 1e4: the relaxed 1.2 Msun C/O white dwarf (Wendland C2, quiet
  model relax_tol 5e-6) from rest for 15 s (~10 t_dyn), explicit against implicit
  Newton-Krylov at K = 10, 45, 100 and 1000 with the settings of the recorded speed runs,
  and K = 45 once more with theta = 0.6 and with BDF2
  (block SGS refreshed every other step, newton_tol 3e-3, Eisenstat-Walker forcing, the
  neighbour-list skin adapted to the last step's motion: skin_safety 2).  One thread per run, so two runs
  share the two cores as the recorded ones did; summary.csv holds each run's
  speed_vs_explicit.  K = 1 (~3600 Newton-Krylov steps, hours) is left out.  About 15 min on
  2 cores from a cached model (2026-12-21); a cold model cache adds the relaxation, ~17 min,
  once (the first job relaxes, the others wait for it and load the model).
threads: 1
resources: {mem_mb: 2000, mem_mb_per_particle: 0.3, runtime: 60, runtime_per_particle: 0.01}
groups:
  - scene: white_dwarf
    fixed: {mass: 1.2, composition: "C12:0.5,O16:0.5", temperature: 1.0e+7, n: 10000,
            kernel: wendland_c2, relax_tol: 5.0e-6, t_end: 15.0, snap_dt: 1.5}
    integrators:
      - integrator: explicit
      - integrator: implicit
        fixed: &speed_settings {solver: newton-krylov, preconditioner: block-sgs, krylov_maxiter: 200,
                jacobian_reuse: steps, jacobian_max_age: 2, newton_tol: 3.0e-3, krylov_forcing: eisenstat-walker,
                regrowth_work_ratio: 1.0, skin_safety: 2.0}
        sweep: {courant_multiple: [10, 45, 100, 1000], theta: [0.5]}
      - integrator: implicit  # the same at K = 45 with theta = 0.6: damps the star's noise (2026-12-21)
        fixed: *speed_settings
        sweep: {courant_multiple: [45], theta: [0.6]}
      - integrator: implicit  # and with BDF2: damps the noise as theta = 0.6 does, second order (2026-12-21)
        fixed: *speed_settings
        sweep: {courant_multiple: [45], implicit_scheme: [bdf2]}
