"""Pictures of packing plans: one frame per state, as a PNG strip and an animated GIF.

A plan is executed with generous execution in the given domain; frame 0 is the
start and frame k the state after step k, captioned with the step. A step that is
not applicable (in the complete domain: a violated constraint) is drawn red with
its unmet preconditions. The scene is read from the packing predicates: objects of
type item, box and (if any) container; `holding`, `held_from_top`, `on_top`,
`box_open`, `in_container`, `top_free`, `clear`, and `not_fragile`, which marks
the fragile items (yellow; sturdy ones are blue, grey when the model has no
fragility). Rendering uses matplotlib's Agg backend; frames are composed with Pillow.
"""

from __future__ import annotations

import io
import textwrap
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from PIL import Image

from concretize.errors import InputError
from concretize.outputs import OutputFile, commit, prepare_file
from concretize.planning.execution import execute, unmet_preconditions
from concretize.planning.grounding import ground
from concretize.strips.model import Atom, Domain, Problem
from concretize.strips.plans import Plan, format_step

FRAME_W, FRAME_H, DPI = 260, 240, 100
BAND_H = 34  # height of a title band, in pixels
FRAMES_PER_ROW = 8
MAX_STEPS = 200  # longer plans are refused: their strip would be too large to look at (and slow to draw)
GIF_MS, GIF_LAST_MS = 900, 2400

Pictures = tuple[OutputFile, OutputFile]  # the PNG strip and the GIF animation

STURDY, FRAGILE, UNKNOWN = "#4c78a8", "#f2c744", "#9e9e9e"
RED, GREEN, BOX, CONTAINER = "#c62828", "#2e7d32", "#8d6e63", "#78909c"


@dataclass
class Frame:
    """One state of the plan as the picture needs it."""

    caption: str
    items: list[str]
    fragile: dict[str, bool | None]  # None: the model does not know fragility
    boxes: list[str]
    stacks: dict[str, list[str]]  # box -> items bottom to top
    open_boxes: set[str]
    containers: dict[str, str]  # item -> its container
    exposed: set[str]  # items whose top is free
    cluttered: set[str]
    held: str | None
    from_top: bool | None  # None: the model has one kind of grasp
    focus: str | None  # the object the last step touched (the empty gripper hovers there)
    unmet: list[str] = field(default_factory=list)  # non-empty: the step was not applicable
    goal: bool | None = None  # set on the last frame


@dataclass
class Storyboard:
    """The frames of one plan and what the plan achieved."""

    title: str
    frames: list[Frame]
    reaches_goal: bool
    violations: int


DRAWN = {"in_container": 2, "on_top": 2, "holding": 1, "box_open": 1, "top_free": 1, "clear": 1,
         "held_from_top": 1, "not_fragile": 1}  # the predicates a frame shows, by their arity  # fmt: skip


def storyboard(domain: Domain, problem: Problem, plan: Plan, title: str | None = None) -> Storyboard:
    """Execute `plan` under GE in `domain` and describe every state (plans of at most MAX_STEPS steps)."""
    types = domain.types.names
    if "item" not in types or "box" not in types:
        raise InputError(f"`show` draws packing domains: domain '{domain.name}' needs the types item and box")
    for name, arity in DRAWN.items():
        if domain.has_predicate(name) and len(domain.predicate(name).parameters) != arity:
            raise InputError(
                f"`show` draws packing domains, where {name} has {arity} argument(s); domain '{domain.name}' "
                f"declares it with {len(domain.predicate(name).parameters)}"
            )
    if len(plan) > MAX_STEPS:
        raise InputError(
            f"the plan has {len(plan)} steps; `show` draws plans of at most {MAX_STEPS} steps "
            "(one frame each); `concretize check` executes longer ones",
            file=plan.file,
        )
    task = ground(domain, problem)
    steps = [task.action(op, args) for op, args in plan.steps]
    run = execute(task, steps)
    items = [o.name for o in problem.objects if "item" in o.types]
    boxes = [o.name for o in problem.objects if "box" in o.types]
    knows_fragility = domain.has_predicate("not_fragile")
    static = set(problem.init)
    fragile = {i: (Atom("not_fragile", (i,)) not in static) if knows_fragility else None for i in items}
    containers = {a.args[0]: a.args[1] for a in problem.init if a.predicate == "in_container"}
    clear_known = domain.has_predicate("clear")
    grasp_kinds = domain.has_predicate("held_from_top")
    stacks: dict[str, list[str]] = {b: [] for b in boxes}
    frames = []
    skipped = set(run.skipped)
    for k, state in enumerate(run.states):
        true = set(task.atoms_of(state)) | task.static_true
        _update_stacks(stacks, true)
        held = next((i for i in items if Atom("holding", (i,)) in true), None)
        if k == 0:
            caption, focus, unmet = "start", None, []
        else:
            op, args = plan.steps[k - 1]
            caption = f"{k}. {format_step(plan.steps[k - 1])}"
            focus = next((a for a in args if a in boxes), next((a for a in args if a in items), None))
            unmet = unmet_preconditions(task, op, args, run.states[k - 1]) if k - 1 in skipped else []
        frames.append(
            Frame(
                caption=caption,
                items=items,
                fragile=fragile,
                boxes=boxes,
                stacks={b: list(s) for b, s in stacks.items()},
                open_boxes={b for b in boxes if Atom("box_open", (b,)) in true},
                containers=containers,
                exposed={i for i in items if Atom("top_free", (i,)) in true},
                cluttered={i for i in items if clear_known and Atom("clear", (i,)) not in true},
                held=held,
                from_top=Atom("held_from_top", (held,)) in true if grasp_kinds and held else None,
                focus=focus,
                unmet=unmet,
            )
        )
    frames[-1].goal = run.reaches_goal
    title = title or f"{problem.name} in {domain.name}"
    return Storyboard(title, frames, run.reaches_goal, len(run.skipped))


def _update_stacks(stacks: dict[str, list[str]], true: set[Atom]) -> None:
    """Keep each box's items in the order they arrived: a new top goes on the stack."""
    for box, stack in stacks.items():
        tops = [a.args[0] for a in true if a.predicate == "on_top" and a.args[1] == box]
        for item in tops:
            if item not in stack:
                stack.append(item)
    held = {a.args[0] for a in true if a.predicate == "holding"}
    for stack in stacks.values():
        stack[:] = [i for i in stack if i not in held]


def _figure(width_px: int, height_px: int):
    from matplotlib.figure import Figure  # drawn by FigureCanvasAgg: no pyplot, no GUI

    return Figure(figsize=(width_px / DPI, height_px / DPI), dpi=DPI)


def _to_image(fig) -> Image.Image:
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")


FLOOR = 2.0  # frame coordinates: 10 x 10, the table and the boxes stand on y = FLOOR
ARM_TOP = 8.7
ARM = "#424242"


@dataclass
class _Layout:
    """Where things go in a frame: item size, table spots, box positions and size."""

    w: float
    h: float
    spot: dict[str, float]
    box_x: dict[str, float]
    bw: float
    bh: float
    flap: float


def _layout(frame: Frame) -> _Layout:
    spacing = 5.4 / max(len(frame.items), 1)
    w = min(1.3, 0.55 * spacing)
    bspacing = 3.6 / max(len(frame.boxes), 1)
    return _Layout(
        w=w,
        h=min(1.1, 0.9 * w),
        spot={item: 0.3 + spacing * (k + 0.5) for k, item in enumerate(frame.items)},
        box_x={b: 6.1 + bspacing * (k + 0.5) for k, b in enumerate(frame.boxes)},
        bw=min(1.7, 0.7 * bspacing),
        bh=3.0,
        flap=min(0.35, 0.12 * bspacing),
    )


def draw_frame(frame: Frame) -> Image.Image:
    """One frame as a FRAME_W x FRAME_H image."""
    from matplotlib.patches import Rectangle

    fig = _figure(FRAME_W, FRAME_H)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
    ax.axis("off")
    bad = bool(frame.unmet)
    background = "#fdecea" if bad else "white"
    border = dict(edgecolor=RED, linewidth=3) if bad else dict(edgecolor="#bbbbbb", linewidth=1)
    ax.add_patch(Rectangle((0.08, 0.08), 9.84, 9.84, facecolor=background, **border))
    color = RED if bad else "black"
    ax.text(5, 9.35, frame.caption, ha="center", va="center", fontsize=7.5, color=color, fontweight="bold")
    ax.plot([0.3, 9.7], [FLOOR, FLOOR], color="#555555", linewidth=1.2)
    layout = _layout(frame)
    _draw_table(ax, frame, layout)
    _draw_boxes(ax, frame, layout)
    _draw_gripper(ax, frame, layout)
    _draw_verdict(ax, frame)
    return _to_image(fig)


def _draw_item(ax, frame: Frame, item: str, x: float, y: float, width: float, height: float) -> None:
    from matplotlib.patches import Rectangle

    fragile = frame.fragile[item]
    color = UNKNOWN if fragile is None else FRAGILE if fragile else STURDY
    ax.add_patch(Rectangle((x - width / 2, y), width, height, facecolor=color, edgecolor="#333333", linewidth=0.8))
    ax.text(x, y + height / 2, item, ha="center", va="center", fontsize=5.5, color="black" if fragile else "white")
    if fragile:
        corner = (x + width / 2 - 0.12, y + height - 0.12)
        ax.text(*corner, "!", ha="center", va="top", fontsize=7, color=RED, fontweight="bold")


def _draw_table(ax, frame: Frame, lay: _Layout) -> None:
    """Containers (lid and button while closed), clutter, and the items not picked yet."""
    from matplotlib.patches import Rectangle

    packed = {i for s in frame.stacks.values() for i in s}
    for item in frame.items:
        x = lay.spot[item]
        if item in frame.cluttered:
            for side in (-1, 1):
                left = x + side * (lay.w / 2 + 0.12) - 0.08
                ax.add_patch(Rectangle((left, FLOOR), 0.16, lay.h * 1.15, facecolor="#bdbdbd", edgecolor="#757575"))
        if item in frame.containers:
            cw, ch = lay.w + 0.3, lay.h + 0.35
            ax.add_patch(Rectangle((x - cw / 2, FLOOR), cw, ch, facecolor="none", edgecolor=CONTAINER, linewidth=1.6))
            top = FLOOR + ch
            if item in frame.exposed:  # the lid swung open
                ax.plot([x - cw / 2, x - cw / 2 - 0.35], [top, top + 0.55], color=CONTAINER, linewidth=2)
            else:
                ax.plot([x - cw / 2, x + cw / 2], [top, top], color=CONTAINER, linewidth=3)
                ax.add_patch(Rectangle((x - 0.15, top), 0.3, 0.18, facecolor=RED, edgecolor="none"))
            ax.text(x, FLOOR - 0.35, frame.containers[item], ha="center", va="center", fontsize=5, color=CONTAINER)
        if item != frame.held and item not in packed:
            _draw_item(ax, frame, item, x, FLOOR + 0.02, lay.w, lay.h)


def _draw_boxes(ax, frame: Frame, lay: _Layout) -> None:
    """Each box, open (flaps out) or closed, with its items bottom to top."""
    for b in frame.boxes:
        x = lay.box_x[b]
        left, right, top = x - lay.bw / 2, x + lay.bw / 2, FLOOR + lay.bh
        ax.plot([left, left, right, right], [top, FLOOR, FLOOR, top], color=BOX, linewidth=2)
        if b in frame.open_boxes:
            ax.plot([left, left - lay.flap], [top, top + 0.5], color=BOX, linewidth=2)
            ax.plot([right, right + lay.flap], [top, top + 0.5], color=BOX, linewidth=2)
        else:
            ax.plot([left, x, right], [top, top + 0.25, top], color=BOX, linewidth=2)
        ax.text(x, FLOOR - 0.35, b, ha="center", va="center", fontsize=5.5, color=BOX)
        stack = frame.stacks[b]
        level = min(lay.h, (lay.bh - 0.1) / max(len(stack), 1))
        for k, item in enumerate(stack):
            _draw_item(ax, frame, item, x, FLOOR + 0.03 + k * level, min(lay.w, lay.bw - 0.2), level * 0.96)


def _draw_gripper(ax, frame: Frame, lay: _Layout) -> None:
    """The held item lifted between table and boxes, gripped from the side or the top; else an open claw."""
    from matplotlib.patches import Polygon

    if frame.held is None:  # hover where the last step happened
        x = lay.box_x.get(frame.focus, lay.spot.get(frame.focus, 5.85)) if frame.focus else 5.85
        ax.plot([x, x], [ARM_TOP, 6.6], color=ARM, linewidth=2)
        ax.plot([x - 0.3, x, x + 0.3], [6.15, 6.6, 6.15], color=ARM, linewidth=2)
        return
    x, y, w, h = 5.2, 5.2, lay.w, lay.h
    _draw_item(ax, frame, frame.held, x, y, w, h)
    if frame.from_top:
        ax.plot([x, x], [ARM_TOP, y + h + 0.25], color=ARM, linewidth=2)
        claw = [(x - 0.3, y + h + 0.25), (x + 0.3, y + h + 0.25), (x + 0.15, y + h), (x - 0.15, y + h)]
        ax.add_patch(Polygon(claw, closed=True, facecolor="#616161"))
    else:
        reach, bar = w / 2 + 0.12, y + h + 0.35
        ax.plot([x, x], [ARM_TOP, bar], color=ARM, linewidth=2)
        ax.plot([x - reach, x + reach], [bar, bar], color=ARM, linewidth=2)
        for side in (-1, 1):
            ax.plot([x + side * reach] * 2, [bar, y + h * 0.35], color=ARM, linewidth=2.2)
    if frame.from_top is not None:
        grasp = "vertical grasp" if frame.from_top else "horizontal grasp"
        ax.text(x, y - 0.35, grasp, ha="center", va="center", fontsize=5, color=ARM)


def _draw_verdict(ax, frame: Frame) -> None:
    """Under the floor: why a step was not applicable, or on the last frame whether the goal holds."""
    if frame.unmet:
        fragile = [a[len("(not_fragile ") : -1] for a in frame.unmet if a.startswith("(not_fragile ")]
        unmet = " ".join(frame.unmet)
        if fragile:
            lines = [
                f"✗ {', '.join(fragile)} {'is' if len(fragile) == 1 else 'are'} fragile",
                *textwrap.wrap(f"unmet: {unmet}", 44),
            ]
        else:
            lines = textwrap.wrap(f"✗ not applicable: {unmet}", 44)
        ax.text(5, 1.42, "\n".join(lines[:3]), ha="center", va="top", fontsize=5.5, color=RED, linespacing=1.1)
    elif frame.goal is not None:
        verdict, color = ("✓ goal reached", GREEN) if frame.goal else ("✗ goal not reached", RED)
        ax.text(5, 1.05, verdict, ha="center", va="center", fontsize=7, color=color, fontweight="bold")


def _text_band(text: str, width: int, color: str = "black", size: float = 9) -> Image.Image:
    """A white band of height BAND_H with one line of text."""
    fig = _figure(width, BAND_H)
    fig.text(8 / width, 0.5, text, ha="left", va="center", fontsize=size, color=color)
    return _to_image(fig)


def _grid(images: list[Image.Image], columns: int) -> Image.Image:
    rows = (len(images) + columns - 1) // columns
    sheet = Image.new("RGB", (columns * FRAME_W, rows * FRAME_H), "white")
    for k, im in enumerate(images):
        sheet.paste(im, ((k % columns) * FRAME_W, (k // columns) * FRAME_H))
    return sheet


def _stack_vertically(parts: list[Image.Image]) -> Image.Image:
    width = max(p.width for p in parts)
    sheet = Image.new("RGB", (width, sum(p.height for p in parts)), "white")
    y = 0
    for p in parts:
        sheet.paste(p, (0, y))
        y += p.height
    return sheet


def _summary(board: Storyboard) -> tuple[str, str]:
    steps = f"{board.violations} step(s) not applicable (red)" if board.violations else "every step applicable"
    verdict = f"{steps}; goal {'reached' if board.reaches_goal else 'NOT reached'}"
    return f"{board.title}: {verdict}", GREEN if board.reaches_goal and not board.violations else RED


LEGEND = "yellow ! = fragile, blue = sturdy (grey: fragility unknown to the model); red frame = step not applicable"


def picture_outputs(out: str | Path | Pictures, inputs=()) -> Pictures:
    """`x.png` (or `x`, `x.gif`): x.png and x.gif, checked and locked before anything is drawn."""
    if isinstance(out, tuple):
        return out
    p = Path(out)
    stem = p.with_suffix("") if p.suffix.lower() in (".png", ".gif") else p
    png = prepare_file(stem.with_name(stem.name + ".png"), inputs)
    try:
        return png, prepare_file(stem.with_name(stem.name + ".gif"), inputs)
    except BaseException:
        png.release()
        raise


def _gif(images: list[Image.Image]) -> bytes:
    frames = [im.convert("P", palette=Image.Palette.ADAPTIVE, colors=64) for im in images]
    durations = [GIF_MS] * (len(frames) - 1) + [GIF_LAST_MS]
    buffer = io.BytesIO()
    frames[0].save(
        buffer, format="GIF", save_all=True, append_images=frames[1:], duration=durations, loop=0, disposal=1
    )
    return buffer.getvalue()


def _png(image: Image.Image) -> bytes:
    buffer = io.BytesIO()
    image.convert("P", palette=Image.Palette.ADAPTIVE, colors=64).save(buffer, format="PNG", optimize=True)
    return buffer.getvalue()


def render_plan(board: Storyboard, out: str | Path | Pictures) -> list[Path]:
    """Write the strip (PNG) and the animation (GIF) of one plan, each whole; returns their paths."""
    png, gif = picture_outputs(out)
    images = [draw_frame(f) for f in board.frames]
    rows = -(-len(images) // FRAMES_PER_ROW)
    columns = -(-len(images) // rows)
    text, color = _summary(board)
    width = columns * FRAME_W
    strip = _stack_vertically(
        [_text_band(text, width, color), _text_band(LEGEND, width, "#555555", 7), _grid(images, columns)]
    )
    return _write_pictures(png, gif, _png(strip), _gif(images))


def render_comparison(boards: list[Storyboard], out: str | Path | Pictures, title: str) -> list[Path]:
    """Several plans one above the other (PNG), and an animation of them side by side in time (GIF)."""
    png, gif = picture_outputs(out)
    rows = [[draw_frame(f) for f in b.frames] for b in boards]
    width = max(len(r) for r in rows) * FRAME_W
    parts = [_text_band(title, width, size=10), _text_band(LEGEND, width, "#555555", 7)]
    for board, images in zip(boards, rows, strict=True):
        text, color = _summary(board)
        parts += [_text_band(text, width, color), _grid(images, len(images))]
    steps = max(len(r) for r in rows)
    timeline = []
    for t in range(steps):
        cells = [r[min(t, len(r) - 1)] for r in rows]
        timeline.append(_stack_vertically(cells))
    return _write_pictures(png, gif, _png(_stack_vertically(parts)), _gif(timeline))


def _write_pictures(png: OutputFile, gif: OutputFile, png_data: bytes, gif_data: bytes) -> list[Path]:
    """The PNG and the GIF replaced as one unit (never a new GIF beside an old PNG)."""
    png.stage(png_data)
    gif.stage(gif_data)
    commit(png, gif)
    return [Path(png.shown), Path(gif.shown)]


def run_visual_demo(
    out_dir: str | Path = ".", planner_name: str = "builtin", out: Callable[[str], None] = print
) -> int:
    """`concretize demo --visual`: the robot packing scenario, default plan above robust plan."""
    from concretize.demos.robot_packing import fragile_items, run_scenario

    pictures = picture_outputs(Path(out_dir) / "robot_packing")
    out("Robot packing (paper IV.B, Fig. 3): learning the missing fragility predicate, then planning.")
    s = run_scenario(planner_name=planner_name)
    out(
        f"Problem '{s.problem.name}': fragile {', '.join(fragile_items(s.problem))}; "
        f"{len(s.traces)} teacher traces, {len(s.learned.candidates)} candidate model(s)"
    )
    judged = [
        (f"Default plan (optimal in M~, P = {s.default.probability:.2f} over the candidate worlds)", s.default),
        (f"Robust plan (P = {s.robust.probability:.2f} over the candidate worlds)", s.robust),
    ]
    boards = []
    for label, j in judged:
        ev = j.in_true_model
        out(f"{label}, cost {j.cost}: {' '.join(j.plan.lines())}")
        out(
            f"  in M*: {'goal reached' if ev.success_ge else 'goal NOT reached'}"
            + (f"; step {ev.failed_step} {ev.failed_action} violates {' '.join(ev.unmet)}" if ev.unmet else "")
        )
        boards.append(storyboard(s.complete, s.problem, j.plan, f"{label}, cost {j.cost}, executed in M*"))
    paths = render_comparison(boards, pictures, "The robot packing scenario, executed in M*")
    for p in paths:
        out(f"wrote {p}")
    return 0
