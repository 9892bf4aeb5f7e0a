description: >-
  The one-zone check of the burning: a uniform periodic box of C/O (128 particles, bcc,
  full hydrodynamics on) from rho in {2e9, 2.6e9, 3e9} g/cc and T in {6e8, 7e8, 8e8} K to the
  runaway (the hottest particle at 1e9 K), implicit at K = 1000 (the burning's step bound,
  max_dlnT = 0.005, sets most steps) and explicit where its Courant steps fit (T >= 7e8 K);
  t_runaway against pynucastro's one-zone integration (t_runaway_rel_error), the final mass
  fractions (X_max_error), the energy bookkeeping, wall time and speed_vs_explicit in
  summary.csv.
threads: 1
resources: {mem_mb: 1000, mem_mb_per_particle: 0.5, runtime: 30, runtime_per_particle: 0.05}
groups:
  - scene: burn_box
    name: hot
    fixed: {nx: 4, t_end: 1000.0, snap_dt: 1000.0}
    sweep: {rho: [2.0e+9, 2.6e+9, 3.0e+9], temperature: [7.0e+8, 8.0e+8]}
    integrators:
      - integrator: explicit
      - integrator: implicit
        sweep: {courant_multiple: [1000]}
  - scene: burn_box
    name: simmering
    fixed: {nx: 4, t_end: 1.0e+5, snap_dt: 1.0e+5, temperature: 6.0e+8}
    sweep: {rho: [2.0e+9, 2.6e+9, 3.0e+9]}
    integrators:
      - integrator: implicit
        sweep: {courant_multiple: [1000]}
