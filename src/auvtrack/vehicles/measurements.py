"""The measurement vector of the vehicle: what its sensors report, in this order.

Position x_n, y_e [m] (navigation fix), heading psi [rad] (compass), water-relative surge and
sway u, v [m/s] (DVL water track), yaw rate r [rad/s] (gyro), ground velocity in NED vel_north,
vel_east [m/s] (DVL bottom track / INS), shaft speed [rad/s] and rudder angle [rad] (actuator
feedback). The sensor model (noise, bias) is :mod:`auvtrack.simulation.sensors`; the labels sit
here, in the lowest layer, so that the scenario schema can check signal names without importing
the simulation.

Examples
--------
>>> MEASUREMENT_LABELS[:3], MEASUREMENT_UNITS[:3]
(('x_n', 'y_e', 'psi'), ('m', 'm', 'rad'))
"""

from auvtrack._layout import extend, layout, units

# the measurement vector (a named layout: ``MEAS.psi`` is psi's index)
MEAS = layout("Measurement", "x_n y_e psi u v r vel_north vel_east shaft_speed rudder_angle",
              units="m m rad m/s m/s rad/s m/s m/s rad/s rad")
MEASUREMENT_LABELS, MEASUREMENT_UNITS = MEAS._fields, units(MEAS)
N_MEAS = len(MEAS)

# a six-degree-of-freedom vehicle's sensors: the same first slots (the horizontal controllers
# read them unchanged), then depth (pressure sensor), heel and pitch (AHRS), heave speed (DVL),
# roll and pitch rates (gyro) and the stern-plane angle (actuator feedback)
MEAS6 = extend("Measurement6", MEAS, "z_d phi theta w p q stern_plane_angle",
               "m rad rad m/s rad/s rad/s rad")
MEASUREMENT6_LABELS, MEASUREMENT6_UNITS = MEAS6._fields, units(MEAS6)
N_MEAS6 = len(MEAS6)
