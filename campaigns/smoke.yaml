description: >-
  CI-sized check of the whole chain (10 runs, about two minutes on 2 cores): tiny Sedov and
  free fall, explicit and implicit at K = 1 and 5, the heat pulse (16^2) explicit and
  implicit at K = 5, and a 128-particle burning box from 9e8 K to its runaway, explicit and
  implicit at K = 100, against the one-zone burn.
threads: 1
resources: {mem_mb: 500, mem_mb_per_particle: 0.5, runtime: 5, runtime_per_particle: 0.01}
groups:
  - scene: sedov
    fixed: {nx: 16, t_end: 0.04, snap_dt: 0.02}
    integrators:
      - integrator: explicit
      - integrator: implicit
        sweep: {courant_multiple: [1, 5]}
  - scene: freefall
    fixed: {n: 200, t_end: 0.2, snap_dt: 0.1}
    integrators:
      - integrator: explicit
      - integrator: implicit
        sweep: {courant_multiple: [1, 5]}
  - scene: heat_pulse
    fixed: {dim: 2, nx: 16, t_end: 0.3, snap_dt: 0.15}
    integrators:
      - integrator: explicit
      - integrator: implicit
        sweep: {courant_multiple: [5]}
  - scene: burn_box
    fixed: {nx: 4, temperature: 9.0e+8, t_end: 10.0, snap_dt: 5.0}
    integrators:
      - integrator: explicit
      - integrator: implicit
        sweep: {courant_multiple: [100]}
