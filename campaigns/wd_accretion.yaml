description: >-
  Accreting white dwarfs: accretion rate x initial mass x K, implicit backward Euler
  with the time-acceleration factor (applied rate = mdot x acceleration); stability map
  Mdot x K, rho_c and T_c evolution.  Needs the wd_accretion scene.
threads: 2
resources: {mem_mb: 2000, mem_mb_per_particle: 1.0, runtime: 60, runtime_per_particle: 0.1}
groups:
  - scene: wd_accretion
    fixed: {composition: "C12:0.5,O16:0.5", temperature: 1.0e+7, n: 2000, relax: true,
            acceleration: 1.0e+11, accreted_composition: "He4:1", accreted_temperature: 1.0e+7,
            t_end: 15.0, snap_dt: 1.5}
    sweep:
      mdot: [1.0e-9, 1.0e-8, 1.0e-7, 1.0e-6]
      mass: [0.6, 1.0, 1.2]
    integrators:
      - integrator: implicit
        fixed: {theta: 1.0, jacobian_reuse: steps}
        sweep: {courant_multiple: [1, 10, 100]}
