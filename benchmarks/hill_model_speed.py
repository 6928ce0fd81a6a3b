"""Speed of the Hill-type muscle model: NumPy-over-batch vs the numba kernel.

Batch of 36 simulations x 6 muscles (one CMA-ES population of the paper's arm/biped models),
random but physiological states. Prints evaluations/s of ``derivatives`` (one evaluation =
one call for the whole batch; muscle-evaluations/s = that x 216) for both backends and their
ratio, then the same for one ``step`` (RK4, 1 ms, default substeps: 2 x 0.5 ms) as the MuJoCo
coupling would call it.

With ``--integrators`` it also runs the integrator accuracy study quoted in
``myomorph/muscles/integrate.py`` (F_MTU errors of Euler/RK4 at 1 ms physics steps against
RK4 with 10 us steps, and the largest |d v / d l_CE| met along the reference trajectories).

Run:  PYTHONPATH=src python benchmarks/hill_model_speed.py [--seconds 1.0] [--integrators]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from myomorph.muscles import derivatives, mus01, stack_params, standard, step
from myomorph.muscles.equilibrium import equilibrium_state

_CONFIGS = [("euler", 1), ("euler", 10), ("rk4", 1), ("rk4", 2)]


def _simulate(P, l_of, u_of, T, n_sub, method, dt=1e-3, track_jacobian=False):
    """F_MTU at the start of each 1 ms step; optionally max |dv/dl_CE| per muscle."""
    l, _ = l_of(0.0)
    x = equilibrium_state(l, 0.01, P)
    Fs, jmax = [], np.zeros(P.n_muscles)
    for k in range(int(round(T / dt))):
        t = k * dt
        l, dl = l_of(t)
        u = u_of(t)
        if track_jacobian:
            eps = 1e-9
            _, vp, _ = derivatives(l, dl, x[0], x[1] + eps, u, P, backend="numba")
            _, vm, _ = derivatives(l, dl, x[0], x[1] - eps, u, P, backend="numba")
            jmax = np.maximum(jmax, np.abs(vp - vm) / (2 * eps))
        x, F = step(x, l, dl, u, dt, P, method, n_substeps=n_sub, backend="numba")
        Fs.append(F)
    return np.array(Fs), jmax


def integrator_study() -> None:
    """Accuracy of Euler/RK4 at 1 ms physics steps (muscles: mus01, standard)."""
    P = stack_params([mus01(), standard()])
    base = np.array([0.264, 0.274])

    def l_switch(t):
        w = 2 * np.pi * 3
        return base + 0.015 * np.sin(w * t), 0.015 * w * np.cos(w * t) + 0 * base

    def u_switch(t):
        return np.array([1.0, 0.0]) if int(t / 0.2) % 2 == 0 else np.array([0.02, 1.0])

    def l_fast(t):
        w = 2 * np.pi * 5
        return base + 0.03 * np.sin(w * t), 0.03 * w * np.cos(w * t) + 0 * base

    scenarios = [("u switching 0<->1 every 0.2 s, l_MTC +-15 mm at 3 Hz, 1.2 s", l_switch, u_switch, 1.2)]
    for u0 in (0.0, 0.05, 0.3):
        scenarios.append((f"u = {u0} held, l_MTC +-30 mm at 5 Hz, 1.0 s", l_fast, lambda t, u0=u0: np.full(2, u0), 1.0))
    print("\nintegrator study (1 ms physics steps; max |F_MTU - F_ref| [N], mus01 / standard)")
    for name, l_of, u_of, T in scenarios:
        F_ref, jmax = _simulate(P, l_of, u_of, T, 100, "rk4", track_jacobian=True)
        print(
            f"  {name}: F_ref in [{F_ref.min():.0f}, {F_ref.max():.0f}] N, max |dv/dl_CE| = "
            f"{jmax[0]:.0f} / {jmax[1]:.0f} 1/s"
        )
        for method, n_sub in _CONFIGS:
            F, _ = _simulate(P, l_of, u_of, T, n_sub, method)
            err = np.abs(F - F_ref).max(axis=0)
            print(f"    {method:5s} substep {1.0 / n_sub:4.2f} ms: {err[0]:9.4f} / {err[1]:9.4f}")


def _rate(fn, seconds: float) -> float:
    """Calls per second of ``fn`` over about ``seconds`` (best of 3 rounds)."""
    fn()
    n = 1
    while True:  # calibrate
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        dt = time.perf_counter() - t0
        if dt > 0.05:
            break
        n *= 2
    reps = max(1, int(n * seconds / 3 / dt))
    best = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        best = max(best, reps / (time.perf_counter() - t0))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.0, help="time per measurement")
    ap.add_argument("--batch", type=int, default=36)
    ap.add_argument("--integrators", action="store_true", help="also run the integrator study")
    args = ap.parse_args()

    muscles = [mus01(), standard(), mus01(F_max=800.0, dF_SEE0=320.0), standard(F_max=500.0), mus01(), standard()]
    P = stack_params(muscles)
    n_m = P.n_muscles
    rng = np.random.default_rng(0)
    shape = (args.batch, n_m)
    l_MTC = 0.264 + rng.uniform(-0.02, 0.02, shape)
    dl_MTC = rng.uniform(-0.3, 0.3, shape)
    u = rng.uniform(0.0, 1.0, shape)
    state = equilibrium_state(l_MTC, u, P)
    gamma, l_CE = state[..., 0, :], state[..., 1, :] + rng.uniform(-0.002, 0.002, shape)
    state = np.stack([gamma, l_CE], axis=-2)

    t0 = time.perf_counter()
    derivatives(l_MTC, dl_MTC, gamma, l_CE, u, P, backend="numba")
    first = time.perf_counter() - t0

    print(f"batch {args.batch} simulations x {n_m} muscles = {args.batch * n_m} muscle evaluations per call")
    print(f"numba first call (compile or load from cache): {first:.3f} s")
    r_np = _rate(lambda: derivatives(l_MTC, dl_MTC, gamma, l_CE, u, P, backend="numpy"), args.seconds)
    r_nb = _rate(lambda: derivatives(l_MTC, dl_MTC, gamma, l_CE, u, P, backend="numba"), args.seconds)
    m = args.batch * n_m
    print(f"derivatives numpy: {r_np:10.0f} batch evals/s ({r_np * m / 1e6:7.3f} M muscle evals/s)")
    print(f"derivatives numba: {r_nb:10.0f} batch evals/s ({r_nb * m / 1e6:7.3f} M muscle evals/s)")
    print(f"ratio numba/numpy: {r_nb / r_np:.1f}x")

    s_np = _rate(lambda: step(state, l_MTC, dl_MTC, u, 1e-3, P, "rk4", backend="numpy"), args.seconds)
    s_nb = _rate(lambda: step(state, l_MTC, dl_MTC, u, 1e-3, P, "rk4", backend="numba"), args.seconds)
    print(f"step rk4 1 ms (2 x 0.5 ms) numpy: {s_np:10.0f} steps/s ({1e6 / s_np:8.1f} us per batch step)")
    print(f"step rk4 1 ms (2 x 0.5 ms) numba: {s_nb:10.0f} steps/s ({1e6 / s_nb:8.1f} us per batch step)")
    print(f"ratio numba/numpy: {s_nb / s_np:.1f}x")
    if args.integrators:
        integrator_study()


if __name__ == "__main__":
    main()
