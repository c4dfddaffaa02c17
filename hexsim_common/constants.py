"""Physical constants used throughout hexsim (SI units)."""

RHO_WATER = 1025.0  # sea water density [kg/m^3]
RHO_AIR = 1.225  # air density [kg/m^3]
G = 9.81  # gravitational acceleration [m/s^2]
RHO_STEEL = 7850.0  # structural steel density [kg/m^3]
RHO_SLURRY = 5000.0  # slurry ballast density [kg/m^3]
WATER_DEPTH = 200.0  # default water depth [m]
