"""The default object manager: detections associated under position noise, labels fused, existence from evidence.

For each detections frame the pipeline calls `begin_frame`, `fuse` for each detection, then `end_frame`:
- `fuse` filters a detection (unknown class, score below the map's `fusion_min_score`, farther than
  `fusion_max_distance`), then associates it with the object that explains it best (`association`): geometry under
  the range-dependent position noise, and labels through the confusion model, so that a chair sometimes called a
  couch stays one object; or it starts a new object. The object's extent, label belief and existence are updated.
- `end_frame` applies negative evidence: each object the camera should have seen in that look (`visibility`) and
  that no detection of the frame came near lowers its existence.
An object shows (`ObjectRecord.shown`) once its existence reaches the map's `existence_threshold`: a one-off
hallucination never does, a real object seen by two robots does sooner, a phantom that shows in a third of the
looks at it fades, and so does an object that was moved or removed once a robot looks at its place again.

The manager keeps `objects`, the records as stored, up to date for the objects touched when `locate_touched` runs
(once per batch), like the paper's manager, so that the pipeline treats both alike.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

from ingest.fusion.association import excess, label_agreement, label_cost, overlap_share
from ingest.fusion.existence import clamp, frame_weight, miss
from ingest.fusion.extent import Extent
from ingest.fusion.labels import ConfusionModel, Evidence, LabelBelief, best_likelihood
from ingest.fusion.parameters import DEFAULT_PARAMETERS, FusionParameters
from ingest.fusion.track import Track
from ingest.fusion.visibility import CameraView
from ingest.fusion.walls import Walls
from ingest.observation import LOW_SCORE, TOO_FAR, UNKNOWN_CATEGORY, FrameView, Observation, Outcome
from ingest.rooms import RoomLocator
from ingest.spatial import GridIndex
from kb.records import LayoutRecord, MapSettings, ObjectRecord

_KEY = ""  # one family in the grids: labels do not separate objects here, the confusion model weighs them
_COARSE = 2.0  # metres: cells of the grid that finds the objects around a camera
_REFILE = 0.05  # metres: an object is filed again in the grids once it moved or grew this much (queries add it)


class FusionObjectManager:
    """Fuses observations into objects by the default rules (module docstring), keeping one map's objects in memory."""

    def __init__(
        self,
        settings: MapSettings,
        objects: Iterable[ObjectRecord],
        next_number: int,
        rooms: RoomLocator,
        *,
        layout: LayoutRecord,
        confusions: ConfusionModel,
        resolve: Callable[[str], str | None],
        last_looks: dict[str, float] | None = None,
        params: FusionParameters = DEFAULT_PARAMETERS,
    ) -> None:
        self.settings = settings
        self.rooms = rooms
        self.params = params
        self.confusions = confusions
        self._resolve = resolve
        self._labels: dict[str, str | None] = {}
        self.walls = Walls(layout, params.door_width)
        self.objects: dict[int, ObjectRecord] = {}
        self.tracks: dict[int, Track] = {}
        self._grid = GridIndex(cell=1.0)
        self._coarse = GridIndex(cell=_COARSE)
        self._filed: dict[int, tuple[float, float, float]] = {}
        self.next_number = next_number
        self.touched: set[int] = set()
        """Numbers of the objects changed since the caller last cleared this set."""
        self.last_looks: dict[str, float] = dict(last_looks or {})
        """The stamp of each robot's last detections frame (for the weight of closely spaced frames)."""
        self._reference_sigma = params.position_sigma(1.5)
        for record in objects:
            track = Track.from_record(record, params)
            self.tracks[record.number] = track
            self.objects[record.number] = record
            self._file(track)
            self.next_number = max(self.next_number, record.number + 1)
        self._frame: FrameView | None = None
        self._view: CameraView | None = None
        self._weight = 1.0
        self._seen: list[tuple[float, float, float, str | None]] = []
        self._hit: list[int] = []
        self.merged: dict[int, int] = {}
        """Objects merged into others since the caller last cleared this: absorbed number -> surviving number."""
        self.aliases: dict[int, int] = {}
        """Every merge since the manager was made (absorbed -> surviving number), never cleared."""

    # ---------------------------------------------------------------- frames
    def begin_frame(self, frame: FrameView) -> None:
        """Start a detections frame: the detections fused until `end_frame` were seen together in this look."""
        self._frame = frame
        self._view = None if frame.pose is None or frame.camera is None else CameraView(frame.pose, frame.camera, self.params)
        self._weight = frame_weight(self.params, self.last_looks.get(frame.robot), frame.stamp)
        self.last_looks[frame.robot] = frame.stamp
        self._seen = []
        self._hit = []

    def end_frame(self) -> None:
        """Close a frame: remember which objects it saw together, merge duplicates of the objects it saw, then apply
        negative evidence: lower the existence of each object the look should have seen and did not."""
        frame, view = self._frame, self._view
        self._frame = self._view = None
        if frame is None:
            return
        key = (frame.robot, frame.seq)
        self._note_together()
        for number in sorted(self._hit):
            track = self.tracks.get(number)
            # Duplicates are born young; an older object is checked every few detections only (cheaper).
            if track is not None and (track.detections <= 8 or track.detections % 8 == 0):
                self._merge_duplicates(track, key)
        if view is None or not self.settings.negative_evidence or self._weight <= 0.0:
            return
        params, walls, seen = self.params, self.walls, self._seen
        reach = view.far + 1.5 + _REFILE
        for number in self._coarse.near(_KEY, view.x, view.y, reach):
            track = self.tracks[number]
            if track.last_hit == key or track.log_odds <= params.log_odds_min:
                continue
            cx, cy = track.centre
            if any(math.hypot(cx - x, cy - y) <= track.radius + r and self._alike(track, c) for x, y, r, c in seen):
                continue  # the frame saw something like it there: not a miss (the detection may have gone to a neighbour)
            expected = view.expected_detection(track.box(), params, walls)
            change = self._weight * miss(params, expected)
            if change < 0.0:
                track.log_odds = clamp(params, track.log_odds + change)
                track.misses += 1
                self.touched.add(number)

    # ---------------------------------------------------------------- detections
    def fuse(self, obs: Observation) -> Outcome:
        """Filter one observation, then associate it with the object that explains it best or start a new one."""
        box = obs.box
        sigma = self.params.position_sigma(obs.robot_distance)
        self._seen.append((box.x, box.y, 0.5 * math.hypot(box.sx, box.sy) + 2.0 * sigma, obs.class_iri))
        if obs.class_iri is None:
            return Outcome(None, UNKNOWN_CATEGORY)
        settings = self.settings
        if obs.score < settings.fusion_min_score:
            return Outcome(None, LOW_SCORE)
        if obs.robot_distance is not None and obs.robot_distance > settings.fusion_max_distance:
            return Outcome(None, TOO_FAR)
        evidence, remainder = self._evidence(obs)
        frame = self._frame
        key = None if frame is None else (frame.robot, frame.seq)
        clipped = (False, False) if self._view is None else self._view.clipped(box)
        track, projected = self._associate(obs, evidence, remainder, sigma, key)
        weight = self._weight if frame is not None else 1.0
        if track is None:
            return Outcome(self._create(obs, evidence, remainder, weight, key, clipped))
        params = self.params
        precision = min(1.0, max(0.25, (self._reference_sigma / sigma) ** 2))
        inside = params.inside_gain if self._view is None else None
        track.extent.update(projected, precision, inside, params.extent_window, clipped)
        track.labels.update(self.confusions, evidence, remainder, self._temper(obs.score))
        if track.last_hit != key or key is None:
            track.add_hit(params, obs.score, obs.robot, weight)
            self._hit.append(track.number)
        track.last_hit = key
        track.detections += 1
        track.score_sum += obs.score
        track.first_seen = min(track.first_seen, obs.stamp)
        track.last_seen = max(track.last_seen, obs.stamp)
        track.reshape()
        self._file(track)
        self.touched.add(track.number)
        return Outcome(track.number)

    def _temper(self, score: float) -> float:
        params = self.params
        if params.label_score_exponent == 0.0:
            return params.label_temper
        return params.label_temper * (score / 0.9) ** params.label_score_exponent

    def _evidence(self, obs: Observation) -> tuple[list[tuple[str, float]], float]:
        """The detection's class scores on known classes, and the mass it puts on none of them."""
        assert obs.class_iri is not None
        if not obs.scores:
            return [(obs.class_iri, obs.score)], max(0.0, 1.0 - obs.score)
        merged: dict[str, float] = {}
        for label, score in sorted(obs.scores.items()):  # sorted: the store keeps them sorted, and sums depend on order
            class_iri = self._labels.get(label, "?")
            if class_iri == "?":
                class_iri = self._labels[label] = self._resolve(label)
            if class_iri is not None and class_iri in self.confusions.classes:
                merged[class_iri] = merged.get(class_iri, 0.0) + score
        if obs.class_iri not in merged:
            merged[obs.class_iri] = obs.score
        total = sum(merged.values())
        if total > 1.0:
            merged = {c: s / total for c, s in merged.items()}
            total = 1.0
        return sorted(merged.items()), 1.0 - total

    def _associate(
        self, obs: Observation, evidence: Evidence, remainder: float, sigma: float, key: tuple[str, int] | None
    ) -> tuple[Track | None, tuple[float, ...]]:
        params = self.params
        box = obs.box
        radius = 0.5 * math.hypot(box.sx, box.sy)
        reach = math.sqrt(params.gate) * sigma
        candidates = self._grid.near(_KEY, box.x, box.y, radius + reach + _REFILE)
        if not candidates:
            return None, ()
        best_l = -1.0
        sigma_z2 = params.height_noise**2 + params.object_noise**2
        sigma2 = sigma * sigma
        best: tuple[float, int] | None = None
        best_projection: tuple[float, ...] = ()
        x, y = box.x, box.y
        for number in candidates:
            track = self.tracks[number]
            cx, cy = track.centre
            if math.hypot(cx - x, cy - y) > track.radius + radius + reach:
                continue  # even the planar excess alone would be beyond the gate
            projected = track.extent.project(box)
            ex_u, ex_v, ex_z = excess(track.extent.edges, projected)
            cost = (ex_u * ex_u + ex_v * ex_v) / sigma2 + ex_z * ex_z / sigma_z2
            if cost > params.gate:
                continue
            if best_l < 0.0:
                best_l = best_likelihood(self.confusions, evidence, remainder)
            labels = label_cost(track.labels, self.confusions, evidence, remainder, best_l)
            if labels > params.label_gate:
                continue
            cost += labels
            if key is not None and track.last_hit == key and (ex_u > 0.0 or ex_v > 0.0):
                cost += params.same_frame_penalty
            if cost <= params.gate and (best is None or (cost, number) < best):
                best = (cost, number)
                best_projection = projected
        if best is None:
            return None, ()
        return self.tracks[best[1]], best_projection

    def _create(
        self, obs: Observation, evidence: Evidence, remainder: float, weight: float, key: tuple[str, int] | None, clipped: tuple[bool, bool]
    ) -> int:
        number = self.next_number
        self.next_number += 1
        labels = LabelBelief()
        labels.update(self.confusions, evidence, remainder, self._temper(obs.score))
        track = Track(number, Extent.of(obs.box, clipped), labels, self.params.prior_log_odds, 1, obs.score, [], obs.stamp, obs.stamp)
        track.add_hit(self.params, obs.score, obs.robot, weight)
        track.last_hit = key
        self._hit.append(number)
        self.tracks[number] = track
        self._file(track)
        self.touched.add(number)
        return number

    def _alike(self, track: Track, class_iri: str | None) -> bool:
        """Whether a detection of `class_iri` (None: a class the ontology does not know) may have been of `track`."""
        if class_iri is None:
            return True
        related = self.confusions.related
        alike = related.get(class_iri, (class_iri,))
        return any(p >= 0.05 and (c == class_iri or c in alike or class_iri in related.get(c, ())) for c, p in track.labels.probabilities(self.confusions).items())

    def _note_together(self) -> None:
        """Objects hit by different detections of one frame are different objects: note it on each (near ones)."""
        hits = [self.tracks[n] for n in self._hit if n in self.tracks]
        reach = 3.0 * self.params.merge_sigma
        for i, a in enumerate(hits):
            for b in hits[i + 1 :]:
                if math.dist(a.centre, b.centre) <= a.radius + b.radius + reach:
                    a.together[b.number] = a.together.get(b.number, 0) + 1
                    b.together[a.number] = b.together.get(a.number, 0) + 1

    def _merge_duplicates(self, track: Track, key: tuple[str, int]) -> None:
        """Merge into one the object `track` and a neighbour that is the same object (see `FusionParameters.merge_*`)."""
        params = self.params
        sigma2 = params.merge_sigma**2
        sigma_z2 = params.height_noise**2 + params.object_noise**2
        x, y = track.centre
        reach = math.sqrt(params.merge_gate) * params.merge_sigma
        for number in sorted(self._grid.near(_KEY, x, y, track.radius + reach + _REFILE)):
            if number == track.number:
                continue
            other = self.tracks[number]
            ox, oy = other.centre
            if math.hypot(ox - x, oy - y) > track.radius + other.radius + reach:
                continue  # too far apart to be close, and their boxes cannot overlap
            if track.seen_apart(other, params.together_share):
                continue
            projected = track.extent.project(other.box())
            ex_u, ex_v, ex_z = excess(track.extent.edges, projected)
            close = (ex_u * ex_u + ex_v * ex_v) / sigma2 + ex_z * ex_z / sigma_z2 <= params.merge_gate
            overlap = overlap_share(track.extent.edges, projected)
            if not close and overlap < params.merge_overlap:
                continue
            mine, theirs = track.labels.probabilities(self.confusions), other.labels.probabilities(self.confusions)
            if label_agreement(mine, theirs) < params.merge_agreement:
                # Look-alike classes (a chair and the couch it is sometimes called) merge only when they overlap.
                if overlap < params.merge_confusable_overlap or label_agreement(mine, theirs, self.confusions.related) < params.merge_agreement:
                    continue
            keep, gone = (track, other) if track.number < other.number else (other, track)
            hit_now = keep.last_hit == key or gone.last_hit == key
            keep.absorb(gone, params)
            if hit_now:
                keep.last_hit = key
            self._forget(gone.number)
            self._file(keep)
            self.touched.add(keep.number)
            for aliases in (self.merged, self.aliases):
                for absorbed, survivor in aliases.items():
                    if survivor == gone.number:
                        aliases[absorbed] = keep.number
                aliases[gone.number] = keep.number
            return

    def _forget(self, number: int) -> None:
        self._filed.pop(number, None)
        self.tracks.pop(number, None)
        self.objects.pop(number, None)
        self._grid.remove(number)
        self._coarse.remove(number)
        self.touched.add(number)

    def _file(self, track: Track) -> None:
        x, y = track.centre
        filed = self._filed.get(track.number)
        if filed is not None and abs(filed[0] - x) < _REFILE and abs(filed[1] - y) < _REFILE and track.radius <= filed[2]:
            return  # filed where it was, with a radius at least as large: the grids still find it
        radius = track.radius + _REFILE
        self._filed[track.number] = (x, y, radius)
        self._grid.put(track.number, _KEY, x, y, radius)
        self._coarse.put(track.number, _KEY, x, y, 0.0)

    # ---------------------------------------------------------------- the object manager's other duties
    def locate_touched(self) -> None:
        """Bring the records of the touched objects up to date and assign them to the rooms holding their centres."""
        threshold = self.settings.existence_threshold
        for number in self.touched:
            track = self.tracks.get(number)
            if track is not None:
                x, y = track.centre
                self.objects[number] = track.record(self.confusions, threshold, self.rooms.locate(x, y))

    def remove(self, number: int) -> ObjectRecord:
        """Forget an object (a person removed it); raises KeyError when there is none."""
        obj = self.objects[number]
        self._forget(number)
        return obj

    def relocate(self, rooms: RoomLocator, layout: LayoutRecord | None = None) -> None:
        """Use a new layout (rooms and walls): every object whose room changes is marked touched."""
        self.rooms = rooms
        if layout is not None:
            self.walls = Walls(layout, self.params.door_width)
        for number, obj in self.objects.items():
            room = rooms.locate(obj.box.x, obj.box.y)
            if room != obj.room:
                obj.room = room
                self.touched.add(number)

    def apply_settings(self, settings: MapSettings) -> None:
        """Use new settings: every object whose shown flag changes with the new threshold is marked touched."""
        self.settings = settings
        for number, obj in self.objects.items():
            shown = obj.existence is not None and obj.existence >= settings.existence_threshold
            if shown != obj.shown:
                obj.shown = shown
                self.touched.add(number)
