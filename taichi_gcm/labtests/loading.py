"""The loading settings of a lab test and their checks (paper section 3, SPEC §5).

What is the same for every test kind; what differs (the paper's rate, the strain cap,
whether a confinement applies) comes from the test's record (``labtests.LabTest``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from taichi_gcm.errors import InputError, SettingError
from taichi_gcm.labtests import LAB_TESTS, lab_test

FOLLOW, FIXED = "follow", "fixed"
MEMBRANES = (FOLLOW, FIXED)          # LoadSettings.membrane
ADAPTIVE = "adaptive"
RATE_CONTROLS = (FIXED, ADAPTIVE)    # LoadSettings.rate_control


def measured_fast(material) -> bool:
    """Whether the tests' fast defaults (``LabTest.default_rate_multiple``, ``default_rate_control``)
    apply to ``material`` (None: a scene without one, the defaults apply): they were measured
    inside issue 15's bounds with the paper's brittle law (GCM-A1); a set with the softening law
    (a fracture energy or a compressive cap) is more rate-sensitive (GCM-G3 at 4x: q_u +3.6 %,
    sigma_t +2.1 % on the paper's coarse specimens, docs/granite.md; 2x not measured), so it runs
    at the paper's rate, fixed, unless told."""
    return material is None or not getattr(material, "softening", False)


@dataclass(frozen=True)
class LoadSettings:
    """Loading protocol of a lab test (SI units; rates in m per quasi-static step).

    rate          : platen speed (default the test's, ``LabTest.default_rate``: 2x the paper's
                    ``LabTest.rate`` for the cylinder tests, the paper's for the disc; the
                    paper's for a softening-law set, ``measured_fast``)
    confinement   : confining stress of a test with a membrane (the triaxial test) [Pa]
    stop_fraction : stop when the stress falls below this fraction of the peak
    max_strain    : stop at this axial strain (Brazilian: platen displacement / D); default
                    the test's ``LabTest.max_strain`` (2% uniaxial and Brazilian, 6% triaxial)
    max_steps     : stop after this many loading steps (None: no cap)
    record_every  : steps between measurements
    servo_gain    : membrane / isotropic servo gain (0 < gain < 1)
    iso_tolerance : isotropic phase ends when each platen and each ring of membrane panels,
                    averaged over the last ``ISO_WINDOW`` records, is within this fraction
                    of the target
    iso_settle    : and when the specimen has stopped creeping under the confinement: over
                    the same records, the platen gap and the membrane panels' mean position
                    each move, as an axial and a lateral strain per step, by less than this
                    fraction of the loading's axial strain rate (rate / height). Without it a
                    membrane met its force tolerance while the specimen still crept inwards:
                    on `small` at 10 MPa the panels moved inwards by a lateral strain of
                    1.2e-4 over the first 5,000 loading steps, half the Poisson expansion of
                    the first 0.2% of axial strain (measured with the hard panel edges of
                    before; with the edge bands a later lateral transient of the panels is
                    left: docs/performance.md). Default inf, the force tolerance alone (the
                    protocol of every run so far); 0.02 is the measured choice to try
    iso_max_steps : cap of the isotropic phase
    max_rate_multiple : rates above this multiple of the paper's are refused: the error-
                    against-run-time study (docs/study.md) finds x8 within 2% and results that
                    depend on the rate at x100 (set it higher to run such a test anyway)
    rate_control  : RATE_CONTROLS: "fixed" (the platen at ``rate`` throughout) or "adaptive"
                    (labtests/adaptive.py: up to 8x ``rate`` while the specimen is quiet and
                    balanced, ``rate`` from its first crack on); None: the test's default
                    (``LabTest.default_rate_control``: adaptive for the disc) when ``rate`` is
                    not given, "fixed" when it is (a rate given is a fixed rate)
    membrane      : how a membrane's panels are driven (MEMBRANES): "follow", at every record
                    their heights and z-centres follow the platens, their widths their distance
                    from the axis, and each holds the confinement on its share of the deformed
                    cylinder's surface (docs/failure.md, "Membrane that follows the specimen");
                    "fixed", the panels keep their heights and z-centres and hold the
                    confinement on their nominal areas (the runs before issue 16)
    """

    rate: float | None = None
    confinement: float = 0.0
    stop_fraction: float = 0.7
    max_strain: float | None = None
    max_steps: int | None = None
    record_every: int = 100
    servo_gain: float = 0.3
    iso_tolerance: float = 0.02
    iso_settle: float = math.inf
    iso_max_steps: int = 200_000
    max_rate_multiple: float = 20.0
    membrane: str = "follow"
    rate_control: str | None = None

    def rate_for(self, test, material=None) -> float:
        """The platen speed of ``test`` (a name or a LabTest): ``rate``, else the test's default
        (the paper's for a ``material`` whose rate sensitivity is not measured: ``measured_fast``)."""
        if self.rate is not None:
            return float(self.rate)
        lab = lab_test(test)
        return lab.default_rate if measured_fast(material) else lab.rate

    def rate_control_for(self, test, material=None) -> str:
        """How the platen speed is controlled in ``test``: ``rate_control``, else the test's
        default when no rate is given (fixed for a ``material`` not ``measured_fast``), else
        "fixed"."""
        if self.rate_control is not None:
            return self.rate_control
        if self.rate is not None or not measured_fast(material):
            return FIXED
        return lab_test(test).default_rate_control

    def resolved(self, test, material=None) -> "LoadSettings":
        """These settings with the rate and rate control of ``test`` (and ``material``) written
        out (what a checkpoint and result.json record: a later default cannot change a run)."""
        from dataclasses import replace
        return replace(self, rate=self.rate_for(test, material),
                       rate_control=self.rate_control_for(test, material))

    def max_strain_for(self, test) -> float:
        """The strain cap of ``test``: ``max_strain``, else the test's default."""
        return lab_test(test).max_strain if self.max_strain is None else float(self.max_strain)

    def validate(self, test: str, geometry: dict | None = None) -> None:
        """Refuse impossible settings; with ``geometry``, also a rate that would crush the
        specimen within a thousand steps."""
        lab = lab_test(test)
        rate, paper = self.rate_for(lab), lab.rate
        if not (math.isfinite(rate) and rate > 0):
            raise InputError(f"loading rate must be a number > 0 (m per step), got {rate}")
        size = geometry.get("height", geometry.get("diameter")) if geometry else math.inf
        if rate > 1e-3 * size:
            when = f"in {size / rate:.0f} steps" if size / rate >= 1.5 else "in a single step"
            raise InputError(f"loading rate {rate:g} m/step would crush the {size * 1e3:.3g} mm specimen "
                             f"{when}; use at most {1e-3 * size:.3g} (default "
                             f"{lab.default_rate:g}, the paper's {paper:g})")
        if geometry and rate > self.max_rate_multiple * paper:     # after the crush check
            raise SettingError(f"loading rate {rate:g} m/step is {rate / paper:.0f}x the paper's "
                               f"quasi-static {lab.name} rate {paper:g}: above ~{self.max_rate_multiple:g}x "
                               "the results depend on the rate (docs/study.md: x8 keeps E and q_u within 2%); "
                               "lower {0}, or pass {1} to run it anyway",
                               "rate", "allow_fast_rate")
        if not (0 < self.stop_fraction < 1):
            raise InputError(f"stop_fraction must be in (0, 1), got {self.stop_fraction}")
        if not (self.confinement >= 0 and math.isfinite(self.confinement)):
            raise InputError(f"confinement must be >= 0, got {self.confinement}")
        if self.confinement > 0 and not lab.membrane:
            confined = ", ".join(t.name for t in LAB_TESTS.values() if t.membrane)
            raise InputError(f"a confinement is only applied in the {confined} test, not the {lab.name} test")
        if self.confinement > 1e9:
            raise InputError(f"confinement {self.confinement / 1e6:g} MPa is implausible: give it in MPa "
                             "(e.g. 10 for 10 MPa)")
        if not (0 < self.servo_gain < 1):
            raise InputError(f"servo_gain must be in (0, 1), got {self.servo_gain}")
        if self.record_every < 1:
            raise InputError("record_every must be >= 1")
        if not (self.iso_settle > 0):
            raise InputError(f"iso_settle must be > 0 (inf: the force tolerance alone), got {self.iso_settle}")
        if self.rate_control is not None and self.rate_control not in RATE_CONTROLS:
            raise InputError(f"rate_control must be one of {', '.join(RATE_CONTROLS)}, got {self.rate_control!r}")
        if self.membrane not in MEMBRANES:
            raise InputError(f"membrane must be one of {', '.join(MEMBRANES)}, got {self.membrane!r}")
