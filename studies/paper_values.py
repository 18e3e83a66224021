"""The numbers Chen et al. (2019) publish for the chen2019 net (DESIGN.md section 2), in one place.

The calibration fits them, ``chen2019_targets`` checks the preset against them and
``paper_study`` sets them beside the reproduced study; keys are ``Deployment.metrics`` names.
"""

from __future__ import annotations

import numpy as np

#: The paper's optimum, eq. (13)'s design vector in stiffness units (section V.B).
X_STAR = np.array([0.50, 2.29, 7.67, 7.80, 4.91])

#: The uncontrolled net, x = 0 (Figs. 19-25 and their text).
UNCONTROLLED = {
    "de": 13.62,
    "flight_distance": 20.0,  # "about", read off Fig. 20
    "max_tension": 565.9,
    "max_tension_distance": 11.1,
    "initial_pilot_vxy": 14.14,  # v0 cos(alpha) of the launch
    "rebound_pilot_vxy": 11.20,
    "final_pilot_vz": 12.5,
}

#: The optimised net, x = x*.
OPTIMUM = {
    "de": 44.64,
    "flight_distance": 120.0,  # "about"; "almost 6 times" the uncontrolled 20 m
    "max_tension": 443.2,
    "rebound_pilot_vxy": 1.03,
    "final_pilot_vz": 12.5,
}

#: x* against x = 0, as the paper states them.
RATIOS = {"de": 3.27, "max_tension": 0.783, "flight_distance": 6.0}
