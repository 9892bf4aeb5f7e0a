description: >-
  What `make run` runs (< 15 min on 2 cores from a fresh clone): speed against accuracy
  of the explicit KDK and the implicit theta-method, K = dt/dt_Courant in 1-20 and
  theta in {0.5, 1}, on the 2D Sedov blast (24^2, to t = 0.1) and the 2D free fall
  (n = 600, to 0.9 t_c); errors against the analytic solutions.
threads: 1
resources: {mem_mb: 1000, mem_mb_per_particle: 0.5, runtime: 10, runtime_per_particle: 0.01}
groups:
  - scene: sedov
    fixed: {nx: 24, t_end: 0.1, snap_dt: 0.05}
    integrators:
      - integrator: explicit
      - integrator: implicit
        fixed: {jacobian_reuse: steps}
        sweep: {courant_multiple: [1, 2, 5, 10, 20], theta: [0.5, 1.0]}
  - scene: freefall
    fixed: {n: 600, t_end: 0.45, snap_dt: 0.15}
    integrators:
      - integrator: explicit
      - integrator: implicit
        sweep: {courant_multiple: [1, 2, 5, 10, 20], theta: [0.5, 1.0]}
