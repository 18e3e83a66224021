"""Effects outside the library, for testing that the workflow says "unexplained".

None of these is ever a candidate: :mod:`tethernet_gym.discrepancy.selection` only tries
:data:`tethernet_gym.discrepancy.effects.EFFECTS`. ``tethernet synth`` can hide them (and
``tethernet effects --all`` lists them) so anyone can check how the workflow behaves on a
disagreement it has no name for.
"""

from __future__ import annotations

from dataclasses import dataclass

from tethernet_gym.discrepancy.effects import Parameter


@dataclass(frozen=True)
class OffLibraryEffect:
    name: str
    experiment: str
    summary: str
    parameters: tuple[Parameter, ...]

    def defaults(self) -> dict[str, float]:
        return {p.name: p.default for p in self.parameters}

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)


def _p(name, unit, default, doc, lower=-1e9, upper=1e9):
    return Parameter(name, unit, lower, upper, default, doc)


OFF_LIBRARY: dict[str, OffLibraryEffect] = {
    e.name: e
    for e in (
        # tensile
        OffLibraryEffect(
            "sensor_gain",
            "tensile",
            "load cell reads (1 + gain) times the force",
            (_p("gain", "1", 0.05, "relative calibration error of the load cell"),),
        ),
        OffLibraryEffect(
            "load_cell_offset",
            "tensile",
            "load cell zero offset",
            (_p("offset_N", "N", 0.5, "force read at zero load"),),
        ),
        OffLibraryEffect(
            "stitch_stiffness_error",
            "tensile",
            "stitches stiffer or softer than Ks",
            (_p("stiffness_factor", "1", 1.15, "true Ks / nominal Ks", 0.1, 10.0),),
        ),
        OffLibraryEffect(
            "stick_slip",
            "tensile",
            "a tearing force that pulses as stitch holes catch and let go",
            (
                _p("amplitude_N", "N", 1.0, "peak of the pulsing force", 0.0),
                _p("period_m", "m", 2e-3, "band length between two catches", 1e-5),
            ),
        ),
        OffLibraryEffect(
            "clamp_slip",
            "tensile",
            "the band slips in its clamps: its length is the crosshead's less a slack",
            (_p("slack_m", "m", 2e-3, "length lost in the clamps"),),
        ),
        OffLibraryEffect(
            "load_cell_jump",
            "tensile",
            "the load cell's zero jumps once during the test (a cable knocked)",
            (
                _p("jump_N", "N", 0.5, "the zero's jump"),
                _p("at_s", "s", 12.0, "time of the jump", 0.0),
            ),
        ),
        # deployment
        OffLibraryEffect(
            "tracking_jump",
            "deployment",
            "the video tracking of one pilot mass jumps to a neighbouring marker",
            (
                _p("jump_m", "m", 0.05, "the jump, along x"),
                _p("at_s", "s", 0.6, "time of the jump", 0.0),
                _p("pilot", "1", 2.0, "which pilot (1-4)", 1.0, 4.0),
            ),
        ),
        OffLibraryEffect(
            "launch_angle_error",
            "deployment",
            "pilot masses launched at alpha + error from oz",
            (_p("angle_error_deg", "deg", 3.0, "launch angle error"),),
        ),
        OffLibraryEffect(
            "pilot_mass_change",
            "deployment",
            "pilot masses heavier or lighter than the model's",
            (_p("mass_factor", "1", 0.8, "true pilot mass / nominal", 0.05, 20.0),),
        ),
        OffLibraryEffect(
            "thread_stiffness_change",
            "deployment",
            "every thread (net, diagonals, risers) stiffer or softer",
            (_p("stiffness_factor", "1", 0.3, "true EA / nominal EA", 0.01, 100.0),),
        ),
        OffLibraryEffect(
            "trigger_delay",
            "deployment",
            "the camera's clock runs late: a frame stamped t shows the net at t + delay",
            (_p("delay_s", "s", 0.01, "clock offset"),),
        ),
        OffLibraryEffect(
            "camera_scale",
            "deployment",
            "the video's length calibration is off by a factor",
            (_p("scale", "1", 1.03, "measured length / true length", 0.1, 10.0),),
        ),
        OffLibraryEffect(
            "camera_tilt",
            "deployment",
            "the camera frame is rotated about x against the model's o-xyz",
            (_p("tilt_deg", "deg", 3.0, "rotation about the x axis"),),
        ),
    )
}
