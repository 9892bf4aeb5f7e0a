description: >-
  Carbon ignition at real time in the near-Chandrasekhar C/O white dwarf: rho_c = 2.6e9
  g/cc (1D model 1.3694 Msun), the matched 1e4-particle star (its relaxed centre within
  4 % of rho_c), a 0.1 Msun core at core_temperature in {6e8, 6.5e8, 7e8} K relaxed with
  the star, run until the hottest particle reaches 1e9 K.  Implicit at K = 10, 100, 1000
  (the burning's step bound, max_dlnT = 0.005, caps the steps near the runaway); explicit
  where its Courant steps fit in 2 hours, 7e8 K only (one-zone runaway 8.1 s; 6.5e8 K:
  39.8 s, 6e8 K: 226 s, the explicit cost estimated from the 7e8 K run's step rate).
  summary.csv: t_runaway, t_runaway_onezone (pynucastro at the relaxed centre), wall time,
  mean dt/dt_Courant, speed_vs_explicit; histories.png: T_c(t) of every run and t_runaway
  against core_temperature beside the one-zone times.  Each core temperature is its own
  relaxed star (the first job of each relaxes it, 2-3 relaxations of ~20 min).
threads: 1
resources: {mem_mb: 2000, mem_mb_per_particle: 0.3, runtime: 120, runtime_per_particle: 0.02}
groups:
  - scene: wd_ignition
    name: hot
    fixed: {n: 10000, t_end: 100.0, snap_dt: 2.0}
    sweep: {core_temperature: [7.0e+8]}  # swept, so that summary.csv has the column
    integrators:
      - integrator: explicit
      - integrator: implicit
        sweep: {courant_multiple: [10, 100, 1000]}
  - scene: wd_ignition
    name: simmering
    fixed: {n: 10000, t_end: 2000.0, snap_dt: 20.0}
    sweep: {core_temperature: [6.0e+8, 6.5e+8]}
    integrators:
      - integrator: implicit
        sweep: {courant_multiple: [10, 100, 1000]}
