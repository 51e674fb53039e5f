"""Table 1 and Fig. 2 from results files (one, or a suite's shards merged), with the paper's figures beside ours."""

from __future__ import annotations

import csv
import io
import json
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

from concretize.data import data_path
from concretize.errors import InputError
from concretize.evaluation import OS_PAPER, TEACH
from concretize.evaluation.domains import benchmark_domains
from concretize.evaluation.results import merge_results, results_files
from concretize.learning.methods import search_methods
from concretize.outputs import Data, commit, prepare_file

COLUMNS = [
    "Doms", "#T",
    "Models BF", "Models SS", "Models OS",
    "Cand. BF", "Cand. SS", "Cand. OS",
    "Time BF", "Time SS", "Time OS",
    "Success SS", "Success OS", "Success Default",
    "Cost inc SS", "Cost inc OS",
    "M* SS", "M* OS",
]  # fmt: skip
# "M* SS": whether the true model is a candidate (=), else a sub-model of it (<), else neither (no).
# The online searches side by side: ours (restart on a dead end) and the paper's.
ONLINE_COLUMNS = [
    "Doms", "#T",
    "Models OS", "Models OS (paper)", "Cand. OS", "Cand. OS (paper)", "Time OS", "Time OS (paper)",
    "Restarts", "Success SS", "Success OS", "Success OS (paper)",
]  # fmt: skip
SAFE_COLUMNS = [
    "Doms", "#T", "Default",
    "Paper SS", "Safe SS", "Paper OS", "Safe OS",
    "Cost inc paper SS", "Cost inc safe SS", "Cost inc paper OS", "Cost inc safe OS",
    "True/sub SS", "True/sub OS", "P=1 fails paper, SS+OS (unnamed)", "P=1 fails safe, SS+OS (unnamed)",
]  # fmt: skip
METHOD_NAMES = {**{m.name: m.display for m in search_methods()}, OS_PAPER: "OS (paper)"}  # the registry's, and ours
GROUPS = {
    1: "One predicate missing at a time",
    2: "Two predicates missing at a time",
    3: "Three predicates missing at a time",
}
DOMAIN_NAMES = {d.name: d.display for d in benchmark_domains()}  # in the registry's order
DASH = "-"


def _paper_rows() -> list[dict]:
    table = json.loads(data_path("paper_table1.json").read_text())
    return [dict(zip(table["columns"], row, strict=True)) for row in table["rows"]]


def _fmt_int(v) -> str:
    return DASH if v is None else f"{v:,}".replace(",", "")


def _fmt_time(v) -> str:
    return DASH if v is None else f"{v:.2f}"


def _fmt_inc(v) -> str:
    return DASH if v is None else f"{v:+.2f}"


def _ours(records: list[dict]) -> list[dict]:
    """One row per configuration, from its BF, SS and OS records."""
    by_config: dict[str, dict[str, dict]] = defaultdict(dict)
    for r in records:
        by_config[r["config"]][r["method"]] = r
    rows = []
    for name, methods in by_config.items():
        any_record = next(iter(methods.values()))
        ok = {m: r for m, r in methods.items() if r.get("status") == "ok"}
        row = {
            "config": name,
            "domain": any_record.get("domain"),
            "n_removed": any_record.get("n_removed"),
            "removed": " ".join(any_record.get("removed", [])),
            "traces": any_record.get("traces"),
            "errors": {m: r["error"] for m, r in methods.items() if r.get("status") == "error"},
        }
        for m in ("bf", "ss", "os", "os-paper"):
            r = ok.get(m)
            row[f"models_{m}"] = r["models_searched"] if r else None
            row[f"candidates_{m}"] = r["candidates"] if r else None
            row[f"time_{m}"] = r["learn_seconds"] if r else None
            row[f"true_{m}"] = r["true_model_found"] if r else None
            row[f"mstar_{m}"] = _mstar(r) if r else None
        row["restarts"] = ok["os"].get("os_restarts") if "os" in ok else None
        bf = methods.get("bf")
        stopped = bf is not None and bf.get("status") == "timeout" and bf.get("model_space") is not None
        row["bf_stopped"] = (bf["models_searched"], bf["model_space"]) if stopped else None
        row["online"] = "os" in methods or "os-paper" in methods
        for m in ("ss", "os", "os-paper"):
            r = ok.get(m)
            row[f"success_{m}"] = f"{r['plan_success']}/{r['tests']}" if r and "plan_success" in r else None
            row[f"cost_inc_{m}"] = r.get("avg_cost_increase") if r else None
            row[f"rescued_{m}"] = _rescued(r) if r else None
        default = next((r for r in ok.values() if "default_success" in r), None)
        row["success_default"] = f"{default['default_success']}/{default['tests']}" if default else None
        row["curve"] = next(
            (ok[m]["candidates_by_traces"] for m in ("ss", "os") if m in ok and ok[m].get("candidates_by_traces")),
            None,
        )
        rows.append(row)
    return sorted(rows, key=lambda r: (r["n_removed"] or 0, r["domain"] or "", r["config"]))


def _mstar(record: dict) -> str | None:
    """`=` if M* is a candidate, `<` if only a sub-model of it is, `no` if neither; None if unknown
    (a record from before `sub_model_found`, without M* among its candidates)."""
    if record.get("true_model_found"):
        return "="
    if "sub_model_found" not in record:
        return None
    return "<" if record["sub_model_found"] else "no"


def _rescued(record: dict, key: str = "robust_success") -> tuple[int, int]:
    """(robust successes, tests) over the held-out problems where the default plan fails."""
    failing = [t for t in record.get("per_test", []) if not t.get("default_success")]
    return sum(1 for t in failing if t.get(key)), len(failing)


def safe_table(records: list[dict]) -> tuple[list[str], list[list[str]]]:
    """Markdown lines and CSV rows: the paper's robust plans (minimal candidates) beside the safe ones."""
    lines = ["| " + " | ".join(SAFE_COLUMNS) + " |", "|" + "---|" * len(SAFE_COLUMNS)]
    csv_rows = [["config", "removed", *SAFE_COLUMNS]]
    by_config: dict[str, dict[str, dict]] = defaultdict(dict)
    for r in records:
        if r.get("status") == "ok" and r["method"] in ("ss", "os") and "safe_success" in r:
            by_config[r["config"]][r["method"]] = r
    for name, methods in sorted(by_config.items(), key=lambda kv: (next(iter(kv[1].values()))["n_removed"], kv[0])):
        any_record = next(iter(methods.values()))
        cells = _safe_cells(methods)
        lines.append("| " + " | ".join(cells) + " |")
        csv_rows.append([name, " ".join(any_record["removed"]), *cells])
    return lines, csv_rows


def _safe_cells(methods: dict[str, dict]) -> list[str]:
    """One configuration's row of the safe table, from its SS and OS records."""
    any_record = next(iter(methods.values()))

    def frac(m: str, key: str) -> str:
        r = methods.get(m)
        return f"{r[key]}/{r['tests']}" if r and key in r else DASH

    def inc(m: str, key: str) -> str:
        r = methods.get(m)
        return _fmt_inc(r.get(key)) if r else DASH

    def truth(m: str) -> str:
        r = methods.get(m)
        if not r:
            return DASH
        return "true" if r["true_model_found"] else "sub" if r.get("sub_model_found") else "no"

    def fails(prefix: str) -> str:
        total = sum(r.get(f"{prefix}certain_failures", 0) for r in methods.values())
        unnamed = sum(r.get(f"{prefix}unnamed_certain_failures", 0) for r in methods.values())
        return f"{total} ({unnamed})"

    return [
        f"{DOMAIN_NAMES.get(any_record['domain'], any_record['domain'])}: {' '.join(any_record['removed'])}",
        _fmt_int(any_record["traces"]),
        f"{any_record.get('default_success', DASH)}/{any_record.get('tests', DASH)}",
        frac("ss", "plan_success"),
        frac("ss", "safe_success"),
        frac("os", "plan_success"),
        frac("os", "safe_success"),
        inc("ss", "avg_cost_increase"),
        inc("ss", "safe_avg_cost_increase"),
        inc("os", "avg_cost_increase"),
        inc("os", "safe_avg_cost_increase"),
        truth("ss"),
        truth("os"),
        fails(""),
        fails("safe_"),
    ]


def safe_summary(records: list[dict]) -> list[str]:
    """Per method: rescues where the default fails, paper's robust plans against the safe ones."""
    out = []
    for m in ("ss", "os"):
        rs = [r for r in records if r.get("status") == "ok" and r["method"] == m and "safe_success" in r]
        if not rs:
            continue
        paper = [_rescued(r) for r in rs]
        safe = [_rescued(r, "safe_success") for r in rs]
        total = sum(b for _, b in paper)
        if not total:
            continue
        won_paper, won_safe = sum(a for a, _ in paper), sum(a for a, _ in safe)
        incs = [t["safe_cost"] - t["optimal_cost"] for r in rs for t in r["per_test"] if "safe_cost" in t]

        def count(key: str) -> int:
            return sum(r.get(key, 0) for r in rs)  # noqa: B023 (used at once)

        out.append(
            f"- {METHOD_NAMES[m]}: where the default plan fails, the paper's robust plans succeed in M* on "
            f"{won_paper} of {total} ({100 * won_paper / total:.0f}%), the safe ones on {won_safe} "
            f"({100 * won_safe / total:.0f}%); safe average cost increase {sum(incs) / len(incs):+.2f}; plans "
            f"failing in M* at P = 1: paper {count('certain_failures')} ({count('unnamed_certain_failures')} "
            f"without a named bet), safe {count('safe_certain_failures')} "
            f"({count('safe_unnamed_certain_failures')} without a named bet)." + _stopped(count)
        )
    return out


def _stopped(count) -> str:
    """The plans the plan time limit stopped (their probability is the best found by then), when any did."""
    paper, safe = count("partial_plans"), count("safe_partial_plans")
    if not paper and not safe:
        return ""
    return f" Stopped by the plan time limit (the best plan found by then): paper {paper}, safe {safe}."


def _cells(row: dict, paper: bool) -> list[str]:
    name = DOMAIN_NAMES.get(row["domain"], row["domain"])
    label = f"{name} (paper)" if paper else f"{name}: {row['removed']}"
    return [
        label,
        _fmt_int(row["traces"]),
        *(_fmt_int(row[f"models_{m}"]) for m in ("bf", "ss", "os")),
        *(_fmt_int(row[f"candidates_{m}"]) for m in ("bf", "ss", "os")),
        *(_fmt_time(row[f"time_{m}"]) for m in ("bf", "ss", "os")),
        *((row[f"success_{m}"] or DASH) for m in ("ss", "os", "default")),
        *(_fmt_inc(row[f"cost_inc_{m}"]) for m in ("ss", "os")),
        *((row.get(f"mstar_{m}") or DASH) for m in ("ss", "os")),
    ]


def _paper_as_row(p: dict) -> dict:
    return {
        "domain": p["domain"],
        "n_removed": p["removed"],
        "traces": p["traces"],
        **{f"models_{m}": p[f"models_{m}"] for m in ("bf", "ss", "os")},
        **{f"candidates_{m}": p[f"candidates_{m}"] for m in ("bf", "ss", "os")},
        **{f"time_{m}": p[f"time_{m}"] for m in ("bf", "ss", "os")},
        **{f"success_{m}": p[f"success_{m}"] for m in ("ss", "os", "default")},
        **{f"cost_inc_{m}": p[f"cost_inc_{m}"] for m in ("ss", "os")},
    }


def table1(records: list[dict]) -> tuple[list[str], list[list[str]]]:
    """Markdown lines of Table 1 and its CSV rows (ours and the paper's, grouped as in the paper)."""
    ours = _ours(records)
    paper = [_paper_as_row(p) for p in _paper_rows()]
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    csv_rows = [["source", "config", "removed", *COLUMNS]]
    counts = sorted({*GROUPS, *(r["n_removed"] for r in ours if r["n_removed"] is not None)})
    for k in counts:
        title = GROUPS.get(k, f"{k} predicates missing at a time")
        group_ours = [r for r in ours if r["n_removed"] == k]
        group_paper = [r for r in paper if r["n_removed"] == k]
        if not group_ours and not group_paper:
            continue
        lines.append(f"| **{title}** |" + " |" * (len(COLUMNS) - 1))
        domains = sorted({r["domain"] for r in group_ours + group_paper}, key=lambda d: list(DOMAIN_NAMES).index(d))
        for d in domains:
            for r in (x for x in group_ours if x["domain"] == d):
                cells = _cells(r, paper=False)
                lines.append("| " + " | ".join(cells) + " |")
                csv_rows.append(["ours", r["config"], r["removed"], *cells])
            for r in (x for x in group_paper if x["domain"] == d):
                cells = _cells(r, paper=True)
                lines.append("| *" + cells[0] + "* | " + " | ".join(cells[1:]) + " |")
                csv_rows.append(["paper", "", "", *cells])
    return lines, csv_rows


def online_table(records: list[dict]) -> tuple[list[str], list[list[str]]]:
    """Markdown lines and CSV rows of our OS (restart on a dead end) beside the paper's (none)."""
    lines = ["| " + " | ".join(ONLINE_COLUMNS) + " |", "|" + "---|" * len(ONLINE_COLUMNS)]
    csv_rows = [["config", "removed", *ONLINE_COLUMNS]]
    for r in (x for x in _ours(records) if x["online"]):
        cells = [
            f"{DOMAIN_NAMES.get(r['domain'], r['domain'])}: {r['removed']}",
            _fmt_int(r["traces"]),
            *(_fmt_int(r[f"{what}_{m}"]) for what in ("models", "candidates") for m in ("os", "os-paper")),
            *(_fmt_time(r[f"time_{m}"]) for m in ("os", "os-paper")),
            _fmt_int(r["restarts"]),
            *((r[f"success_{m}"] or DASH) for m in ("ss", "os", "os-paper")),
        ]
        lines.append("| " + " | ".join(cells) + " |")
        csv_rows.append([r["config"], r["removed"], *cells])
    return lines, csv_rows


def summary(records: list[dict]) -> list[str]:
    """What the table does not show: rescues where the default fails, true model found, errors."""
    ours = _ours(records)
    out = []
    for m in ("ss", "os", "os-paper"):
        got = [r[f"rescued_{m}"] for r in ours if r[f"rescued_{m}"]]
        won, total = sum(a for a, _ in got), sum(b for _, b in got)
        if total:
            by_domain = []
            for d in sorted({r["domain"] for r in ours}, key=lambda d: list(DOMAIN_NAMES).index(d)):
                here = [r[f"rescued_{m}"] for r in ours if r["domain"] == d and r[f"rescued_{m}"]]
                if here:
                    by_domain.append(f"{DOMAIN_NAMES[d]} {sum(a for a, _ in here)}/{sum(b for _, b in here)}")
            out.append(
                f"- {METHOD_NAMES[m]} robust plans succeed in M* on {won} of {total} held-out problems where the "
                f"default plan fails ({100 * won / total:.0f}%; {', '.join(by_domain)})."
            )
    for m in ("bf", "ss", "os", "os-paper"):
        found = [r for r in ours if r[f"true_{m}"] is not None]
        if found:
            yes = sum(1 for r in found if r[f"true_{m}"])
            out.append(
                f"- {METHOD_NAMES[m]}: the true model (M*'s edits, up to renaming) is a candidate in "
                f"{yes} of {len(found)} configurations."
            )
        sub = [r for r in ours if r.get(f"mstar_{m}") == "<"]
        if sub:
            out.append(
                f"- {METHOD_NAMES[m]}: a sub-model of the true model (some of M*'s edits, no others) but not M* "
                f"is a candidate in {len(sub)} configurations ({', '.join(r['config'] for r in sub)}); "
                "`concretize compare` shows which edits the traces did not need."
            )
    stopped = [r for r in ours if r["bf_stopped"]]
    if stopped:
        judged = "; ".join(f"{r['config']} {r['bf_stopped'][0]:,} of {r['bf_stopped'][1]:,}" for r in stopped)
        where = "1 configuration" if len(stopped) == 1 else f"{len(stopped)} configurations"
        out.append(
            f"- BF stopped at the time limit in {where}; the models it had judged (tested, or refuted by a failing "
            f"ancestor's repairs, in whole cost levels) of the canonical models within the bounds: {judged}."
        )
    restarted = [f"{r['config']} ({r['restarts']})" for r in ours if r["restarts"]]
    if restarted:
        out.append(
            f"- OS restarted from M~ with every trace so far (iterations) in {', '.join(restarted)}: the "
            "previous candidates could not be extended to explain the next trace within --max-changes."
        )
    for m in ("ss", "os", "os-paper"):
        empty = [r["config"] for r in ours if r[f"candidates_{m}"] == 0]
        if empty:
            why = (
                "OS as in the paper keeps only the previous iteration's candidates, so an early wrong one can "
                "leave nothing that passes a later trace within --max-changes, the weakness the paper names"
                if m == "os-paper"
                else "no model within the bounds explains every trace"
            )
            out.append(
                f"- {METHOD_NAMES[m]} finished without any candidate model in {', '.join(empty)}: its robust "
                f"plans count as failures ({why})."
            )
    for r in ours:
        for m, err in r["errors"].items():
            out.append(f"- error in {r['config']} {m}: {err}")
    return out


def _count_axes(ax, title: str, top: int, legend_size: int) -> None:
    """One domain's panel of candidate counts against traces: integer ticks, and a symlog scale
    (linear up to 10, logarithmic above) when the counts reach past 20."""
    from matplotlib.ticker import MaxNLocator, ScalarFormatter

    ax.set_title(title)
    ax.set_xlabel("number of traces")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if top > 20:
        ax.set_yscale("symlog", linthresh=10)
        ax.yaxis.set_major_formatter(ScalarFormatter())
    else:
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylim(bottom=-0.3, top=top + 1)
    ax.grid(True, alpha=0.3)
    if ax.lines:
        ax.legend(fontsize=legend_size, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)


LEGEND_MOST = 24  # legend entries per panel: a legend of thousands takes matplotlib minutes
PLOT_MOST = 200  # curves drawn per panel of Fig. 2 (thousands take minutes and show nothing)


def _legend_label(config: str, k: int, n: int) -> str:
    """The `k`-th of `n` lines' legend label: the first LEGEND_MOST - 1 named, then one for the rest."""
    if n <= LEGEND_MOST or k < LEGEND_MOST - 1:
        return config
    return f"(and {n - LEGEND_MOST + 1} more)" if k == LEGEND_MOST - 1 else "_nolegend_"


def figure2(records: list[dict]) -> dict[str, bytes]:
    """Fig. 2: candidate models against the number of traces, one line per configuration."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    rows = [r for r in _ours(records) if r["curve"]]
    fig = Figure(figsize=(12, 5.5))
    domains = [d for d in DOMAIN_NAMES if any(r["domain"] == d for r in rows)] or ["rovers"]
    axes = fig.subplots(1, len(domains), squeeze=False)[0]
    for ax, d in zip(axes, domains, strict=True):
        here = [x for x in rows if x["domain"] == d]
        drawn = here[:PLOT_MOST]
        for k, r in enumerate(drawn):
            xs = [k + 1 for k, v in enumerate(r["curve"]) if v is not None]
            ys = [v for v in r["curve"] if v is not None]
            label = _legend_label(r["config"], k, len(drawn))
            if len(here) > len(drawn) and label.startswith("(and "):
                label = f"(and {len(here) - LEGEND_MOST + 1} more, {len(drawn) - LEGEND_MOST + 1} of them drawn)"
            ax.plot(xs, ys, marker="o", label=label)
        top = max((v for r in rows if r["domain"] == d for v in r["curve"] if v is not None), default=0)
        _count_axes(ax, DOMAIN_NAMES[d], top, legend_size=7)
    axes[0].set_ylabel("candidate models")
    fig.suptitle("Candidate models vs number of traces (Fig. 2)")
    fig.tight_layout()
    images = {}
    for kind in ("png", "svg"):
        buffer = io.BytesIO()
        fig.savefig(buffer, format=kind, dpi=150)
        images[f"fig2.{kind}"] = buffer.getvalue()
    return images


def _teaching_rows(records: list[dict]) -> list[dict]:
    rows = [r for r in records if r.get("method") == TEACH]
    order = list(DOMAIN_NAMES)  # an error record names no domain
    return sorted(rows, key=lambda r: (r.get("n_removed") or 0, order.index(r.get("domain", order[0])), r["config"]))


def _teaching_verdict(r: dict) -> str:
    """Whether suggested traces reach the own order's final set with at most half as many traces, or why not."""
    if r.get("status") != "ok":
        why = r.get("error") or r.get("reason") or "the time limit stopped the learning"
        return f"no curve ({r.get('status')}: {why})"
    n, own, sug = r["traces"], r["traces_to_final_own"], r["traces_to_final_suggested"]
    if own == 1:
        return "moot: the first trace, shared by both curves, already gives the final set"
    if sug is not None and sug <= n / 2:
        return f"met: {sug} of {n} traces"
    if sug is not None:
        room = n // 2 - 1
        leaves = f"leaves room for {room} suggested" if room else "leaves no suggested trace"
        return f"reached with {sug} of {n} traces; at most {n / 2:g} (the target) {leaves} after the shared first"
    verdicts = {p["verdict"] for p in r.get("picks", [])}
    last = r["curve_suggested"][-1]
    stopped = r.get("stopped")
    if stopped:
        truth = "M* among them" if stopped["m_star_candidate"] else "M* not among them"
        k, n_c = stopped["traces"], stopped["candidates"]
        return (
            f"not reached: after {k} trace{'s' * (k != 1)} every pool problem was useless for the {n_c} "
            f"candidate{'s' * (n_c != 1)} ({truth}); the final set has {r['final_candidates']}"
        )
    if verdicts == {"useless"}:
        why = "every pool problem was useless: no demonstration on them tells the candidates apart"
    else:
        why = (
            f"the pool's best problems split less than the own traces: {last} candidates left after "
            f"{len(r['curve_suggested'])} traces, the final set has {r['final_candidates']}"
        )
    return f"not reached in {n} traces; {why}"


def teaching(records: list[dict]) -> list[str]:
    """Markdown table of the teaching curves: candidates per trace, in the own order and as suggested."""
    rows = _teaching_rows(records)
    if not rows:
        return []
    lines = [
        "| configuration | #T | final | own order | suggested | traces to final (own) | (suggested) | target |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ok = r.get("status") == "ok"
        lines.append(
            "| "
            + " | ".join(
                [
                    r["config"],
                    str(r.get("traces", DASH)),
                    str(r.get("final_candidates", DASH)),
                    " ".join(_fmt_int(v) for v in r.get("curve_own", [])) or DASH,
                    " ".join(_fmt_int(v) for v in r.get("curve_suggested", [])) or DASH,
                    _fmt_int(r.get("traces_to_final_own")) if ok else DASH,
                    _fmt_int(r.get("traces_to_final_suggested")) if ok else DASH,
                    _teaching_verdict(r),
                ]
            )
            + " |"
        )
    return lines


def teaching_figure(records: list[dict]) -> bytes:
    """teaching.png: candidates against traces, own order (solid) and suggested (dashed), per domain."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    rows = [r for r in _teaching_rows(records) if r.get("status") == "ok"]
    domains = [d for d in DOMAIN_NAMES if any(r["domain"] == d for r in rows)] or ["rovers"]
    fig = Figure(figsize=(12, 5.5))
    axes = fig.subplots(1, len(domains), squeeze=False)[0]
    for ax, d in zip(axes, domains, strict=True):
        here = [r for r in rows if r["domain"] == d]
        top = 0
        for i, r in enumerate(here):
            color = None
            for key, style, label in (("curve_own", "-o", "own"), ("curve_suggested", "--x", "suggested")):
                points = [(k + 1, v) for k, v in enumerate(r.get(key, [])) if v is not None]
                if not points:
                    continue
                shown = _legend_label(f"{r['config']} ({label})", 2 * i + (label != "own"), 2 * len(here))
                (line,) = ax.plot(*zip(*points, strict=True), style, color=color, label=shown)
                color = line.get_color()
                top = max(top, *(v for _, v in points))
        _count_axes(ax, DOMAIN_NAMES[d], top, legend_size=6)
    axes[0].set_ylabel("candidate models")
    fig.suptitle("Teaching curve: the configuration's own traces (solid) and suggested ones (dashed)")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=150)
    return buffer.getvalue()


def teaching_picks(records: list[dict]) -> list[str]:
    """Markdown table of every suggested trace: what suggest predicted, and what learning then left."""
    lines = [
        "| configuration | trace | problem | score | verdict | predicted for M* (best-worst) | left | "
        "M* a candidate | pool problems that split |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in _teaching_rows(records):
        for k, p in enumerate(r.get("picks", []), start=2):
            predicted = p.get("predicted_for_m_star")
            cells = [
                r["config"],
                str(k),
                p["problem"],
                f"{p['score']:.2f}",
                p["verdict"],
                DASH if predicted is None else f"{predicted[0]}-{predicted[1]}",
                f"{p['candidates_before']} -> {_fmt_int(p['candidates_after'])}",
                "yes" if p.get("m_star_candidate") else "no",
                f"{p.get('pool_splitting', DASH)}/{p.get('pool', DASH)}",
            ]
            lines.append("| " + " | ".join(cells) + " |")
    return lines if len(lines) > 2 else []


def write_report(results: str | Path | Sequence[str | Path], out: str | Path, warn=None) -> list[Path]:
    """Write table1.md, table1.csv, online.csv, safe.csv, fig2.png and fig2.svg into `out`; returns their paths.
    With teaching-curve records (method `teach`) also teaching.md and teaching.png (only those, with no other).

    `results` is a results file, or several files and directories (`merge_results`: the
    shards of a suite, say). `warn` is told of every line that is not a complete record (left out).
    """
    files = results_files(results)
    found = merge_results(files)
    everything = found.records
    for problem in found.problems:
        if warn:
            warn(problem)
    if not everything:
        raise InputError("no complete records (run `concretize bench` first)", file=", ".join(map(str, files)))
    records = [r for r in everything if r["method"] != TEACH]
    teach = [r for r in everything if r["method"] == TEACH]
    d = Path(out)
    names = ("table1.md", "table1.csv", "online.csv", "safe.csv", "fig2.png", "fig2.svg") if records else ()
    names += ("teaching.md", "teaching.png") if teach else ()
    targets = [prepare_file(d / name, files) for name in names]  # checked and locked before the drawing
    listed = ", ".join(f"`{f.name}`" for f in files)
    source = listed if len(files) == 1 else f"{len(files)} files ({listed})"
    contents = teaching_files(teach, source) if teach else {}
    if records:
        contents.update(_table_files(records, found, source, len(files)))
    for name, target in zip(names, targets, strict=True):
        target.stage(contents[name])
    commit(*targets)  # the tables and figures of one report replaced as one unit
    return [Path(t.shown) for t in targets]


def _table_files(records: list[dict], found, source: str, files: int = 1) -> dict[str, Data]:
    """table1.md, table1.csv, online.csv, safe.csv, fig2.png and fig2.svg; `source` names the results files read."""
    lines, rows = table1(records)
    online_lines, online_rows = online_table(records)
    versions = sorted({r.get("version", "?") for r in records})
    them = "it" if files == 1 else "them"
    rejected = f" ({len(found.problems)} line(s) of {them} left out, see the warnings)" if found.problems else ""
    md = [
        "# Table 1: ours beside the paper's",
        "",
        f"{len(records)} records from {source}{rejected} (concretize {', '.join(versions)}). "
        "Times in seconds; a dash is a timeout (or no run), as in the paper. Italic rows are the paper's own figures. "
        "M* SS / M* OS (ours): `=` the true model is a candidate (up to renaming), `<` only a sub-model of it is "
        "(some of its edits, no others), `no` neither (`concretize compare`).",
        "",
        *lines,
        "",
        *summary(records),
        "",
    ]
    safe_lines, safe_rows = safe_table(records)
    if len(safe_rows) > 1:
        md += [
            "## Safe robust plans beside the paper's",
            "",
            "Paper: the robust plan over the minimal candidates (caution 0). Safe: over the candidates and their safe "
            "completions (learning/completion.py, the default caution of `concretize plan`). True/sub: the true model, "
            "or a sub-model of it (M* minus some edits), is a candidate. P=1 fails: plans that fail in M* although "
            "reported at probability 1, in brackets those whose report names no bet.",
            "",
            *safe_lines,
            "",
            *safe_summary(records),
            "",
        ]
    if len(online_rows) > 1:
        md += [
            "## Online search: ours beside the paper's",
            "",
            "OS restarts an iteration from M~ with every trace so far when the previous candidates cannot be "
            "extended to explain its trace within the bounds (docs/search.md); OS (paper) ends empty there. "
            "Restarts: the iterations that restarted.",
            "",
            *online_lines,
            "",
        ]
    return {
        "table1.md": "\n".join(md),
        "table1.csv": _csv(rows),
        "online.csv": _csv(online_rows),
        "safe.csv": _csv(safe_rows),
        **figure2(records),
    }


def teaching_files(teach: list[dict], source: str) -> dict[str, Data]:
    """teaching.md (the curves, every suggested trace) and teaching.png."""
    versions = sorted({r.get("version") or "?" for r in teach})
    md = [
        "# Teaching curves: the configuration's own traces against suggested ones",
        "",
        f"{len(teach)} records from {source} (concretize {', '.join(versions)}). Candidate models after each "
        "trace: in the configuration's order, and with traces 2, 3, ... picked by `concretize suggest` from a pool "
        "of generated problems and demonstrated by M*. Both start from the configuration's first trace. The "
        "target: the suggested traces reach the own order's final set (or a subset of it) with at most half as "
        "many traces as the configuration has. Plot: teaching.png.",
        "",
        *teaching(teach),
        "",
        "## The suggested traces",
        "",
        *teaching_picks(teach),
        "",
    ]
    return {"teaching.md": "\n".join(md), "teaching.png": teaching_figure(teach)}


def _csv(rows: list[list]) -> str:
    text = io.StringIO()
    csv.writer(text).writerows(rows)
    return text.getvalue()
