"""The constants of the default fusion: sensor noise, gates, evidence weights. One frozen dataclass, passed down.

The map settings (`kb.records.MapSettings`) hold what a person tunes per map (the existence threshold, the score and
range filters, negative evidence on or off, a default camera); these are the model's physics and are the same for
every map. Each is documented with where its default comes from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class FusionParameters:
    # ------------------------------------------------------------------ position noise (metres)
    depth_noise: tuple[float, float, float] = (0.02, 0.02, 0.004)
    """σ of a detection's position along the line of sight, a + b·d + c·d² at range d: RGB-D depth error grows about
    quadratically with range (Khoshelham and Elberink 2012 measured ~1.5 cm at 1 m to ~7 cm at 5 m for structured
    light), plus box-fitting error, which grows with the pixels' footprint."""
    localization_noise: float = 0.06
    """σ of the robot's own position (AMCL-style localizers hold a few centimetres to a decimetre)."""
    heading_noise: float = 0.025
    """σ of the robot's heading, radians (~1.5°); it moves a detection sideways by σ·d."""
    height_noise: float = 0.03
    """σ of a detection's height (no localization error vertically)."""
    object_noise: float = 0.04
    """σ of an object's own estimate, added to the detection's: what is left of other robots' and other times' drift."""
    # ------------------------------------------------------------------ association
    gate: float = 11.34
    """Largest squared normalised excess (see `association`) for a detection to join an object: χ²(3) at 99 %."""
    label_gate: float = 9.0
    """Largest label cost, -2·ln(compatibility), for a detection to join an object of another label (e^-4.5 ≈ 1 %):
    look-alikes listed by the confusion model pass, other pairs (at its floor) never do."""
    same_frame_penalty: float = 9.0
    """Added cost of joining an object that another detection of the same frame has already joined (one camera frame
    seldom shows one object twice), unless the two boxes overlap (pieces of one large object)."""
    merge_sigma: float = 0.15
    """σ of the offset between two estimates of one object made at different times or by different robots (each
    robot's localization drifts on its own): two objects closer than that, relative to their sizes, are one."""
    merge_gate: float = 6.0
    """Largest squared normalised excess between two objects for them to be merged (χ²(3) at 90 %)."""
    merge_overlap: float = 0.5
    """Two objects also merge when one covers this share of the other (pieces of one large object)."""
    merge_agreement: float = 0.3
    """...provided their class posteriors agree at least this much (Σ_c P_a(c) P_b(c)), and they were not often hit
    in the same frame (see `together_share`)."""
    merge_confusable_overlap: float = 0.6
    """Objects of look-alike classes (a chair and the couch it is sometimes called) merge only when one covers at
    least this share of the other."""
    together_share: float = 0.25
    """Two objects hit in the same frames in at least this share of the frames that hit the rarer one are two."""
    # ------------------------------------------------------------------ extents
    inside_gain: float = 0.3
    """How much an edge seen inside the current estimate pulls it in, relative to one seen outside: partial views
    are common and say little about where an edge is, so edges are estimated as expectiles (τ = 1/(1+0.3) ≈ 0.77)."""
    extent_window: int = 20
    """Detections an object's extent averages over at most, so that it keeps adapting (a moved object)."""
    # ------------------------------------------------------------------ labels
    confusion_floor: float = 0.002
    """P(top label is B | class A) for pairs the confusion model does not list."""
    label_temper: float = 0.5
    """Exponent on each detection's label likelihood: consecutive frames are not independent looks."""
    label_score_exponent: float = 4.0
    """The exponent is further scaled by (score / 0.9) ** this: a detector's low-confidence outputs are wrong more
    often than their scores say (detectors are overconfident), so they count for less."""
    # ------------------------------------------------------------------ existence (log-odds)
    prior_existence: float = 0.2
    """P(an object exists) before its first detection counts (a first detection is often wrong)."""
    hit_weight: float = 1.0
    """Log-odds a detection adds at the pivot score."""
    score_weight: float = 8.0
    """Log-odds per unit of score above the pivot (a well-scored detection says more)."""
    score_pivot: float = 0.75
    score_ceiling: float = 0.95
    """Scores above this count as this: a detector's 0.99 is no surer than its 0.95, and no single detection may carry
    an object past the default threshold (prior + the largest hit < logit(0.8): a one-off never shows)."""
    new_robot_bonus: float = 0.6
    """Log-odds added by the first detection from each further robot: another robot's view is a more independent look."""
    false_rate: float = 0.3
    """Rate at which a place with nothing there yields a detection in a frame that looks at it (repeating phantoms)."""
    max_detection: float = 0.9
    """Chance a detector fires on a real object fully in view, close and big enough."""
    apparent_size: float = 0.25
    """Angular size (radians; ~160 px of a 640 px image over 58°) from which an object is as reliably detected as it
    gets; smaller or farther things are detected proportionally less often (a bottle at 2.5 m about half the time)."""
    min_expected: float = 0.35
    """A look counts as a miss only when the object was expected with at least this probability."""
    fov_margin: float = 0.06
    """Radians kept off each side of the field of view when deciding what a camera should have seen (heading error)."""
    range_margin: float = 0.2
    """Metres kept off the camera's depth range likewise."""
    vertical_share: float = 0.6
    """Share of an object's height that must fall in the vertical field of view for it to count as in view."""
    door_width: float = 0.8
    """Width of the opening in the wall at each door of the layout (a little narrower than most doors: conservative)."""
    log_odds_min: float = -4.0
    log_odds_max: float = 7.0
    """Existence log-odds are kept in this range, so that an object once certain can still fade when it is gone."""
    evidence_interval: float = 0.4
    """Seconds between a robot's frames for them to count as fully independent looks; faster frames count partly."""

    @property
    def prior_log_odds(self) -> float:
        p = self.prior_existence
        return math.log(p / (1.0 - p))

    def position_sigma(self, distance: float | None) -> float:
        """σ of a detection's planar position at `distance` (2 m when the range is unknown), its object's included."""
        d = 2.0 if distance is None else distance
        a, b, c = self.depth_noise
        depth = a + b * d + c * d * d
        heading = self.heading_noise * d
        return math.sqrt(depth * depth + self.localization_noise**2 + heading * heading + self.object_noise**2)


DEFAULT_PARAMETERS = FusionParameters()
