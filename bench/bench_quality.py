"""Map quality of the paper's fusion and the default fusion, side by side, on simulated houses.

Each simulated house (`vimantic.simulator.generate`: seeded floor plans of three sizes, furniture, repeating phantoms,
one-off hallucinations, confused labels with directional quirks, range-dependent box noise, localization drift) is
streamed, with one robot and with two, into a fresh in-memory map in each mode; the report manager
(`queries.report.build_report`) scores the objects the map shows against the ground truth, under the paper's criterion
(same class, boxes' nearest points closer than 0.20 m) and under footprint IoU ≥ 0.25:
success (precision) = right / shown, recall = detected / ground-truth objects, F1.

`python -m bench --only quality` prints the summary rows in the benchmark table; `python -m bench.bench_quality`
prints every house and the summary (`--quick` for a smaller set).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from dataclasses import dataclass
from typing import Any

from rich.console import Console
from rich.table import Table

from bench.common import Result

MODES = ("paper", "default")
HOUSES = ("small", "medium", "large")


@dataclass(frozen=True)
class Case:
    house: str
    seed: int
    robots: int


@dataclass(frozen=True)
class Quality:
    """One map's report: objects shown, reference objects, and the distance and IoU scores."""

    case: Case
    mode: str
    detections: int
    shown: int
    reference: int
    precision: float
    recall: float
    f1: float
    iou_precision: float
    iou_recall: float
    iou_f1: float


def cases(quick: bool) -> list[Case]:
    seeds = (1, 2) if quick else (1, 2, 3)
    houses = ("small", "medium") if quick else HOUSES
    return [Case(house, seed, robots) for house in houses for seed in seeds for robots in (1, 2)]


def measure(case: Case, simulation: Any) -> list[Quality]:
    """Both modes' reports on one simulated stream."""
    from ingest import LayoutIn, parse_body
    from queries.report import build_report
    from vimantic.api.report import GroundTruthIn, ground_truth_references
    from vimantic.service import Service

    body = "\n".join(json.dumps(m) for m in simulation.messages).encode()
    out = []
    for mode in MODES:
        with Service.open(None) as service:
            service.ingestion.put_map("sim", LayoutIn.model_validate({**simulation.layout, "settings": {"mode": mode}})).result()
            parsed, rejected = parse_body(body)
            service.ingestion.ingest("sim", parsed, rejected=rejected, partial=True).result()
            references, _ = ground_truth_references(
                GroundTruthIn.model_validate(simulation.ground_truth), service.objects, service.ingestion.room_categories
            )
            report = build_report(service.kb, service.objects, service.ingestion.room_categories, "sim", references)
        d, i = report.distance, report.iou
        out.append(
            Quality(case, mode, report.detections, report.map_objects, report.reference_objects,
                    d.precision or 0.0, d.recall or 0.0, d.f1 or 0.0, i.precision or 0.0, i.recall or 0.0, i.f1 or 0.0)
        )
    return out


def evaluate(quick: bool, progress: Console | None = None) -> list[Quality]:
    from vimantic.simulator import generate

    results: list[Quality] = []
    for case in cases(quick):
        simulation = generate(case.seed, robots=case.robots, house=case.house)
        results.extend(measure(case, simulation))
        if progress is not None:
            p, d = results[-2], results[-1]
            progress.print(f"  {case.house} seed {case.seed}, {case.robots} robot(s): success {p.precision:.3f} → {d.precision:.3f}, F1 {p.f1:.3f} → {d.f1:.3f}")
    return results


def summary(results: list[Quality], mode: str, robots: int) -> dict[str, float]:
    """Mean and worst house of each rate, for one mode and robot count."""
    chosen = [q for q in results if q.mode == mode and q.case.robots == robots]
    out: dict[str, float] = {}
    for name in ("precision", "recall", "f1", "iou_precision", "iou_recall", "iou_f1"):
        values = [getattr(q, name) for q in chosen]
        out[name] = statistics.fmean(values)
        out["min_" + name] = min(values)
    return out


TARGETS = {"precision": "≥ 95 %", "f1": "≥ 90 %"}
NAMES = {"precision": "success (precision)", "recall": "recall", "f1": "F1", "iou_precision": "success (IoU ≥ 0.25)",
         "iou_recall": "recall (IoU ≥ 0.25)", "iou_f1": "F1 (IoU ≥ 0.25)"}


def run(quick: bool) -> list[Result]:
    """Rows for the benchmark table: the default mode's mean over houses, the paper's as the peer."""
    results = evaluate(quick, Console(stderr=True))
    rows = []
    n = len(cases(quick)) // 2
    for robots in (1, 2):
        paper, default = summary(results, "paper", robots), summary(results, "default", robots)
        for name in ("precision", "recall", "f1", "iou_f1"):
            rows.append(
                Result(
                    "quality", f"{NAMES[name]}, {robots} robot{'s' if robots > 1 else ''} (mean of {n} houses)", 100 * default[name], "%",
                    peer="paper mode", peer_value=100 * paper[name], target=TARGETS.get(name),
                    note=f"worst house {100 * default['min_' + name]:.1f} % (paper {100 * paper['min_' + name]:.1f} %)",
                )
            )
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.bench_quality", description=__doc__)
    parser.add_argument("--quick", action="store_true", help="two seeds of the small and medium houses")
    args = parser.parse_args()
    console = Console(width=max(140, Console().width))
    results = evaluate(args.quick, Console(stderr=True))
    houses = Table(title="Map quality per simulated house (distance criterion 0.20 m): paper → default")
    for column in ("house", "seed", "robots", "detections", "ground truth", "shown", "success", "recall", "F1"):
        houses.add_column(column, justify="left" if column == "house" else "right")
    for p, d in zip(results[0::2], results[1::2]):
        houses.add_row(
            p.case.house, str(p.case.seed), str(p.case.robots), f"{p.detections:,}", str(p.reference), f"{p.shown} → {d.shown}",
            f"{p.precision:.3f} → {d.precision:.3f}", f"{p.recall:.3f} → {d.recall:.3f}", f"{p.f1:.3f} → {d.f1:.3f}",
        )
    console.print(houses)
    table = Table(title=f"Mean over {len(results) // 4} houses per robot count (worst house in brackets)")
    for column in ("measure", "robots", "paper", "default", "target"):
        table.add_column(column, justify="left" if column == "measure" else "right")
    for robots in (1, 2):
        paper, default = summary(results, "paper", robots), summary(results, "default", robots)
        for name in NAMES:
            table.add_row(
                NAMES[name], str(robots), f"{paper[name]:.3f} ({paper['min_' + name]:.3f})", f"{default[name]:.3f} ({default['min_' + name]:.3f})",
                {"precision": "≥ 0.95", "f1": "≥ 0.90"}.get(name, ""),
            )
    console.print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
