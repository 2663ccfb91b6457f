"""Where one driving roll-out frame spends its time, part by part (not a test: prints figures).

A frame of the roll-out is: the simulator step (``CarSimulator.step``), the bird's-eye render
(``TrackRenderer.frame``: one ``cv2.warpAffine`` of the road map, the car drawn with
``cv2.fillPoly`` and the Python around them), ``cv2.pyrDown`` to 125x125, OpenCV's HOG
and the clip/scale of its vector, and what ``DrivingEnv.step`` adds in Python (action
check, info dict); "observation (corner)" is what a step computes since issue 36 (render,
pyrDown and HOG of the 243x243 corner the HOG reads, into reused buffers; the env's memory of
poses met again is off here, as every round replays the same poses); "rest of env.step" is
the whole step less its timed parts (the call overhead, and caches that are colder in a
real step than in a part timed alone). Each
part is timed on the same pre-recorded states and frames of a random-action episode, and
the renderer is timed against the plain reference renderer kept below (the frame as first
written, with 2-vectors) side by side in one process, with their ratio; the two are
checked to give the same pixels.

Every figure is the minimum over ``--rounds`` interleaved rounds, as CPU time of the
process (``time.process_time``, what the frame costs) and wall time (what it takes on this
machine now; on a shared machine the wall time includes waiting for a core).

    python benchmarks/bench_driving_frame.py
    python benchmarks/bench_driving_frame.py --frames 700 --rounds 15 --view car
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import cv2
import numpy as np

from shiv.domains.driving.env import DrivingEnv
from shiv.domains.driving.render import CAR, GRASS, TrackRenderer, _fixed


def reference_frame(renderer: TrackRenderer, state) -> np.ndarray:
    """The car-centred frame computed step by step with 2-vectors (the renderer before)."""

    def car_polygon(centre, heading):
        fwd = np.array([np.cos(heading), np.sin(heading)])
        side = np.array([-fwd[1], fwd[0]])
        half = 0.5 * renderer.car_length * renderer.ppu
        nose = centre + half * fwd
        rear = centre - half * fwd
        return np.array([nose, rear + 0.6 * half * side, rear - 0.6 * half * side])

    aligned = renderer.view == "car"
    up = state.heading if aligned else -np.pi / 2
    h = np.array([np.cos(up), np.sin(up)])
    r = np.array([-h[1], h[0]])
    car_map = (np.array([state.x, state.y]) - renderer.origin) * renderer.ppu
    linear = np.column_stack([r, -h])
    offset = car_map - linear @ renderer.car_pixel
    img = cv2.warpAffine(
        renderer._map,
        np.column_stack([linear, offset]),
        (renderer.size, renderer.size),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=GRASS,
    )
    tri = car_polygon(renderer.car_pixel, -np.pi / 2 if aligned else state.heading)
    cv2.fillPoly(img, [_fixed(tri)], CAR, cv2.LINE_AA, 4)
    return img


def per_frame(fn: Callable[[int], object], n: int) -> tuple[float, float]:
    """(CPU ms, wall ms) per call of ``fn(i)`` for i in range(n)."""
    cpu, wall = time.process_time(), time.perf_counter()
    for i in range(n):
        fn(i)
    return 1e3 * (time.process_time() - cpu) / n, 1e3 * (time.perf_counter() - wall) / n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=700, help="frames per round (a roll-out)")
    parser.add_argument("--rounds", type=int, default=9)
    parser.add_argument("--trial-seed", type=int, default=5000, help="track (development seed)")
    parser.add_argument("--view", default="car_north", choices=["car_north", "car"])
    args = parser.parse_args()
    n = args.frames
    env = DrivingEnv(trial_seed=args.trial_seed, view=args.view)
    env.OBSERVATION_MEMORY_BYTES = 0  # every round replays the same poses: draw each frame
    env.reset(seed=args.trial_seed)
    actions = np.random.default_rng(args.trial_seed).integers(3, size=n)
    start = env.get_state()
    states = []
    for a in actions:
        env.step(int(a))
        states.append(env.get_state().car)
    renderer, hog = env.renderer, env.features
    frames = [renderer.frame(s) for s in states]
    if not all(
        np.array_equal(f, reference_frame(renderer, s)) for f, s in zip(frames, states, strict=True)
    ):
        raise SystemExit("the renderer and the reference renderer disagree: not comparable")
    smalls = [np.ascontiguousarray(hog.downsample(f)) for f in frames]
    raw = [hog.hog.compute(s, winStride=hog.win_stride).reshape(-1) for s in smalls]
    root = hog._root_multiplicity
    inverses = []
    for st in states:
        linear = (
            renderer._north if args.view == "car_north" else renderer._window_linear(st.heading)
        )
        inverse = np.empty((2, 3))
        inverse[:, :2] = linear
        inverse[:, 2] = (np.array([st.x, st.y]) - renderer.origin) * renderer.ppu
        inverse[:, 2] -= linear @ renderer.car_pixel
        inverses.append(inverse)
    triangles = [
        _fixed(renderer._car_polygon(renderer.car_pixel, s.heading, renderer.ppu)) for s in states
    ]
    canvas = frames[0].copy()

    def simulate(i):
        env.simulator.step(states[i - 1] if i else start.car, int(actions[i]), env.np_random)

    def clip_scale(i):
        out = raw[i].copy()
        np.clip(out, 0.0, 1.0, out=out)
        out *= root

    def env_step(i):
        if i == 0:
            env.set_state(start)
        env.step(int(actions[i]))

    parts: dict[str, Callable[[int], object]] = {
        "render (reference)": lambda i: reference_frame(renderer, states[i]),
        "render": lambda i: renderer.frame(states[i]),
        "  of which warpAffine": lambda i: cv2.warpAffine(
            renderer._map,
            inverses[i],
            (renderer.size, renderer.size),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=GRASS,
        ),
        "  of which fillPoly": lambda i: cv2.fillPoly(canvas, [triangles[i]], CAR, cv2.LINE_AA, 4),
        "simulator step": simulate,
        "pyrDown": lambda i: hog.downsample(frames[i]),
        "HOG": lambda i: hog.hog.compute(smalls[i], winStride=hog.win_stride),
        "clip and scale": clip_scale,
        "features (all three)": lambda i: hog(frames[i]),
        "observation (corner)": lambda i: (setattr(env, "_state", states[i]), env._observe()),
        "action check and info": lambda i: (
            env.action_space.contains(int(actions[i])),
            env._info(False),
        ),
        "env.step (whole frame)": env_step,
    }
    best = {name: (np.inf, np.inf) for name in parts}
    for _ in range(args.rounds):
        for name, fn in parts.items():
            cpu, wall = per_frame(fn, n)
            best[name] = (min(best[name][0], cpu), min(best[name][1], wall))
    step_cpu, step_wall = best["env.step (whole frame)"]
    accounted = [
        best[k] for k in ("simulator step", "observation (corner)", "action check and info")
    ]
    python_cpu = step_cpu - sum(c for c, _ in accounted)
    python_wall = step_wall - sum(w for _, w in accounted)
    print(
        f"driving frame, view={args.view}, track {args.trial_seed}, {n} frames x "
        f"{args.rounds} rounds (min), OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads"
    )
    print(f"{'part':<26}{'CPU ms':>9}{'wall ms':>9}{'share of CPU':>14}")
    for name, (cpu, wall) in best.items():
        print(f"{name:<26}{cpu:9.3f}{wall:9.3f}{100 * cpu / step_cpu:13.1f}%")
    print(
        f"{'rest of env.step':<26}{python_cpu:9.3f}{python_wall:9.3f}"
        f"{100 * python_cpu / step_cpu:13.1f}%"
    )
    before, after = best["render (reference)"], best["render"]
    print(
        f"render before/after: CPU {before[0]:.3f} -> {after[0]:.3f} ms "
        f"(x{before[0] / after[0]:.2f}), wall {before[1]:.3f} -> {after[1]:.3f} ms "
        f"(x{before[1] / after[1]:.2f}); per frame saved {before[0] - after[0]:.3f} ms CPU "
        f"of {step_cpu:.3f}"
    )


if __name__ == "__main__":
    main()
