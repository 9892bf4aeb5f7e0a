"""Physical constants and astronomical units, CGS (CODATA 2018; IAU 2015 nominal Msun)."""

G_NEWTON = 6.67430e-8         # cm^3 g^-1 s^-2
C_LIGHT = 2.99792458e10       # cm/s
H_PLANCK = 6.62607015e-27     # erg s
K_BOLTZMANN = 1.380649e-16    # erg/K
M_ELECTRON = 9.1093837015e-28  # g
AMU = 1.66053906660e-24       # g (atomic mass unit m_u)
M_PROTON = 1.67262192369e-24  # g
E_CHARGE = 4.80320471e-10     # esu (elementary charge, CODATA 2018)
A_RADIATION = 7.565733250e-15  # erg cm^-3 K^-4 (4 sigma_SB / c)
M_SUN = 1.98841e33            # g (GM_sun / G)
KM = 1.0e5                    # cm
YEAR = 3.15576e7              # s (Julian year)
