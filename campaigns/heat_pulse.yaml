description: >-
  Heat conduction alone: the Gaussian temperature pulse of the heat_pulse scene (2D, 128^2
  particles, to t = 0.6 s, its width^2 almost doubled; one output at the end, so no step is
  cut for a snapshot), explicit at C_D = 0.1 and 0.3 of h^2 / D (0.3 is the measured edge of
  stability) against the implicit theta-method at K = 3-100 times the explicit step (0.1 h^2 /
  D), theta = 1/2 (second order) and 1 (backward Euler); errors against the analytic pulse,
  wall time and Newton iterations in summary.csv.  A few minutes on 2 cores.
threads: 1
resources: {mem_mb: 1000, mem_mb_per_particle: 0.2, runtime: 20, runtime_per_particle: 0.005}
groups:
  - scene: heat_pulse
    fixed: {dim: 2, nx: 128, t_end: 0.6, snap_dt: 0.6}
    integrators:
      - integrator: explicit
        sweep: {diffusion_factor: [0.1, 0.3]}
      - integrator: implicit
        fixed: {solver: direct}
        sweep: {courant_multiple: [3, 10, 30, 100], theta: [0.5, 1.0]}
