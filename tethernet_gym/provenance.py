"""Where each value of the chen2019 preset comes from: the paper, inferred, calibrated, chosen.

The paper's Table 1 (the net's parameters) was lost; ``docs/parameters.md`` is rendered from
this table and the preset by ``python -m studies.parameter_table``, so the two never drift
apart.
"""

from __future__ import annotations

PAPER = "paper"
INFERRED = "inferred"
CALIBRATED = "calibrated"
CHOSEN = "chosen"

#: field -> (origin, reason). Fields not listed are numerics or bookkeeping (see NetConfig).
CHEN2019_ORIGINS: dict[str, tuple[str, str]] = {
    "n_knots": (PAPER, "N_lambda = 10 knots on each contour line (section VI.A)"),
    "n_stitches": (PAPER, "N_xi = 10 stitches per band in the net (section VI.A)"),
    "launch_speed": (
        INFERRED,
        "v0 = 20 m/s: the pilots' speed in the xy plane starts at "
        "14.14 m/s = 20 sin 45 deg (Fig. 22)",
    ),
    "launch_angle_deg": (INFERRED, "alpha = 45 deg, with v0 the natural reading of 14.14 m/s"),
    "pilot_mass": (
        INFERRED,
        "the pilots end at 12.5 m/s along oz from 14.14 m/s with the net "
        "at rest: by momentum they carry 88 % of the 1.85 kg total",
    ),
    "net_mass": (INFERRED, "1.85 kg total (section VI.A) less four pilot masses"),
    "gravity_model": (
        PAPER,
        "eq. (8) on a geostationary orbit; in the free-falling launcher "
        "frame only the tidal term is left (about 1e-6 m/s^2)",
    ),
    "orbit_radius": (PAPER, "R = 42300 km (section VI.A)"),
    "radial_direction": (
        CHOSEN,
        "the paper does not orient o-xyz against R; the tidal term is too small for this to matter",
    ),
    "w_open": (PAPER, "w > 0.6, the 'industrial requirement' of section V.A"),
    "w_end": (PAPER, "the run ends when w falls to 0.05 (section VI.B)"),
    "distance_reference": (
        INFERRED,
        "the paper's 'tethered-net' is the 1.85 kg system with "
        "its pilots: distance follows that centre of mass",
    ),
    "start_noise": (
        CHOSEN,
        "0.1 mm of seeded noise on the stowed knots: a folded net is "
        "never exactly symmetric, and a symmetric start lets round-off "
        "decide the symmetry breaking",
    ),
    "w_arm": (
        CHOSEN,
        "the end test is armed once w has passed 0.2, so the stowed net "
        "(w about 0) does not end the run at once",
    ),
    "dt": (
        CHOSEN,
        "1e-4 s, as related work; checked against the stability bound and kept "
        "where the undamped energy error stays below 0.5 %",
    ),
    "t_max": (CHOSEN, "20 s, longer than the paper's longest run (about 120 m at 12.5 m/s)"),
    "diagonals": (CHOSEN, "corner-to-corner lines through the knots (topology docstring)"),
    "band_layout": (PAPER, "one band beside each contour segment (section II)"),
    "stowed_size": (CHOSEN, "the folded net as a flat square of this side, all threads slack"),
    "launcher_radius": (CHOSEN, "pilots start this far from the oz axis"),
    "side_length": (
        CALIBRATED,
        "lost with Table 1; a 12 m net, inside the 10-20 m of related work",
    ),
    "riser_length": (CALIBRATED, "lost with Table 1"),
    "thread_EA": (
        CALIBRATED,
        "contour and inner lines: a soft braided mesh (lost with "
        "Table 1); bounded so that omega_max dt <= 0.6 at dt",
    ),
    "diagonal_EA": (
        CALIBRATED,
        "the corner-to-corner lines carry the pilots' pull: about a "
        "1 mm Dyneema line at its nominal modulus",
    ),
    "riser_EA": (CALIBRATED, "lost with Table 1"),
    "thread_damping_ratio": (CALIBRATED, "lost with Table 1"),
    "stitch_lag": (
        CALIBRATED,
        "a of the net's bands is not given (the tensile band's is "
        "0.30); the fit prefers stitches that overlap little",
    ),
    "band_start_ratio": (
        CALIBRATED,
        "L0 of the net's bands is not given: they engage from the stowed state",
    ),
    "band_end_ratio": (CALIBRATED, "L_Nxi of the net's bands is not given"),
    "stiffness_unit": (CALIBRATED, "the unit of x is not given; x is Ks in this many N/m"),
    "band_damping_time": (
        CALIBRATED,
        "Cs / Ks of the net's bands (the tensile band has "
        "0.923 / 628.7 = 1.5 ms); at x = 7.8 Cs = 1.07 N s/m, "
        "near the tested 0.923",
    ),
}
