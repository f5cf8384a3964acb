"""Per-seed analyses of `rollerdem reproduce` (scripts/reproduce.py holds what they share). Each function takes the
Report, adds its tables, figures and trends, and returns the report's title. The paper's numbers are the seeds'
texts (../shared/seeds/); where a paper's curve exists only as a figure caption, rollerdem's curve is drawn alone
and the report says so."""
import math
import re

import numpy as np
import matplotlib.pyplot as plt

from reproduce import fmt_ms, harmonic, mean_sd


def _depth_columns(case, prefix="settlement_"):
    """settlement_<d>mm columns of a case: [(d in mm, column)] by depth."""
    out = []
    for k in case.row:
        m = re.fullmatch(prefix + r"([0-9.]+)mm", k)
        if m:
            out.append((float(m.group(1)), k))
    return sorted(out)


def _region_names(series, quantity="porosity"):
    """The [[measure]] names of a regions series: {name: [column of each circle or sphere]}."""
    out = {}
    for k in series:
        m = re.fullmatch(r"(.+)_([0-9]+)_" + quantity, k)
        if m:
            out.setdefault(m.group(1), []).append(k)
    return out


def _row_at(series, t):
    """Index of the last row at or before time t (the first row if none)."""
    idx = np.nonzero(series["time"] <= t + 1e-12)[0]
    return int(idx[-1]) if len(idx) else 0


def _run_start(case):
    p = case.series("passes")
    return float(p["t_start"][0]) if p and len(p.get("t_start", [])) else 0.0


def _layers_by_pass(case, top=False):
    """Mean porosity of the [layers] bands when the roller is placed (pass 0) and at every pass's end:
    (passes, mean porosity, per-band array [pass][band]); with top=True the moving top (m) at those times."""
    lay = case.series("layers")
    end = case.series("pass_layers")
    i0 = _row_at(lay, _run_start(case))
    if top:
        return np.concatenate([[lay["top"][i0]], end.get("top", [])])
    bands = sorted(k for k in lay if re.fullmatch(r"band[0-9]+_porosity", k))
    first = np.array([lay[b][i0] for b in bands])
    rows = [first] + [np.array([end[b][k] for b in bands]) for k in range(len(end.get("pass", [])))]
    per_band = np.array(rows)
    return np.arange(len(rows)), per_band.mean(axis=1), per_band


# ---------------------------------------------------------------------------------------------------- seed 004
# Table 3 (3.64 kg module, 299 mm/s, 40 passes): depth (mm), experiment, the seed's LS-DYNA DEM (mm)
SEED004_TABLE3 = [(0, 15.83, 15.51), (50, 3.06, 2.59), (100, 0.59, 0.56), (150, 0.29, 0.32), (200, 0.15, 0.11)]
# Table 4: percentage porosity change after 40 passes at 25/75/125/175/225 mm
SEED004_TABLE4 = {3.64: [20.91, -3.84, -1.35, -0.18, -0.42], 5.46: [38.71, -3.90, -3.15, -1.62, -0.95]}
SEED004_TABLE4_DEPTHS = [25, 75, 125, 175, 225]


def seed004(r):
    st = r.study("modules")
    groups = st.groups("roller.mass")
    if not groups:
        r.text("No case of the modules study completed.")
        return "seed 004: impact roller (no results)"
    depths = _depth_columns(groups[0][1][0])
    passes = int(min(c["passes"] for _, cs in groups for c in cs))  # passes completed (a stopped case: so far)
    r.text(f"## Table 3: displacement by depth, 3.64 kg module at 299 mm/s (rollerdem after {passes} passes, the paper after 40)")
    r.text("")
    light = [cs for (m,), cs in groups if abs(float(m) - 3.64) < 1e-9]
    rows = []
    for d, col in depths:
        paper = [p for p in SEED004_TABLE3 if abs(p[0] - d) < 1e-9]
        ours = fmt_ms([c[col] for c in light[0]], 1e3) if light else "n/a"
        rows.append([f"{d:g}", f"{paper[0][1]:.2f}" if paper else "-", f"{paper[0][2]:.2f}" if paper else "-", ours])
    r.table(["depth (mm)", "experiment (mm)", "seed's LS-DYNA (mm)", "rollerdem (mm)"], rows)
    if r.ci:
        r.text("The CI chamber is 70 mm deep with 10-16 mm spheres and runs 2 passes: its depths are 0/25/50 mm and its "
               "numbers are not the paper's; the table's rows at other depths have no rollerdem value.")
        r.text("")

    # Fig. 6: displacement against passes, both masses, every depth
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    surface = {}
    for (m,), cs in groups:
        curves = []
        for c in cs:
            s = c.series("settlement")
            if s and len(s.get("passes", [])):
                curves.append((s["passes"], s))
        if not curves:
            continue
        n = min(len(p) for p, _ in curves)
        x = curves[0][0][:n]
        for d, col in depths:
            y = np.mean([1e3 * s[col][:n] for _, s in curves], axis=0)
            ax.plot(x, y, marker="o", ms=3, ls="-" if abs(float(m) - 3.64) < 1e-9 else "--", label=f"{float(m):g} kg, {d:g} mm")
        surface[float(m)] = [c[depths[0][1]] for c in cs]
    ax.scatter([40], [15.83], color="k", marker="*", s=80, label="experiment, 3.64 kg, 0 mm (40 passes)", zorder=5)
    ax.scatter([40], [15.51], color="gray", marker="x", s=60, label="seed's DEM, 3.64 kg, 0 mm", zorder=5)
    ax.set_xlabel("passes")
    ax.set_ylabel("vertical displacement (mm)")
    ax.legend(fontsize=7)
    r.figure(fig, "fig6_displacement_by_pass.png", "Fig. 6: vertical displacement against passes at each depth, both module masses "
             "(rollerdem; the paper's curve is a caption only, its 40-pass surface points are marked)")

    # Table 4 and Fig. 13: porosity change and relative density from the measurement spheres
    t4 = []
    rd_rows, rd_values = [], []
    names = None
    change = {}
    for (m,), cs in groups:
        per_name = {}
        for c in cs:
            reg = c.series("regions")
            if not reg:
                continue
            names = _region_names(reg)
            i0 = _row_at(reg, _run_start(c))
            for name, cols in names.items():
                p0 = np.mean([reg[k][i0] for k in cols])
                p1 = np.mean([reg[k][-1] for k in cols])
                rel = [k.replace("_porosity", "_relative_density") for k in cols]
                dr = np.mean([reg[k][-1] for k in rel]) if all(k in reg for k in rel) else math.nan
                per_name.setdefault(name, []).append((100 * (p1 - p0) / p0, dr, p0, p1))
        for name, vals in per_name.items():
            change[(float(m), name)] = [v[0] for v in vals]
            t4.append([f"{float(m):g}", name, fmt_ms([v[2] for v in vals]), fmt_ms([v[3] for v in vals]), fmt_ms([v[0] for v in vals])])
            rd_rows.append([f"{float(m):g}", name, fmt_ms([100 * v[1] for v in vals])])
            rd_values += [v[1] for v in vals]
    r.text("## Table 4: porosity change after the passes, by depth (measurement spheres)")
    r.text("")
    r.text("The paper, after 40 passes at 25/75/125/175/225 mm: 3.64 kg " + " / ".join(f"{v:+.2f}" for v in SEED004_TABLE4[3.64]) +
           " %; 5.46 kg " + " / ".join(f"{v:+.2f}" for v in SEED004_TABLE4[5.46]) + " %.")
    r.text("")
    if t4:
        r.table(["module (kg)", "spheres", "porosity before", "porosity after", "change (%)"], t4)
        r.text("## Fig. 13: relative density from e_max 0.853 and e_min 0.632 (the paper's maxima: 72.9 % for 3.64 kg and 60 % for "
               "5.46 kg, which contradict its own statement that the heavier module densifies more; rollerdem's below)")
        r.text("")
        r.table(["module (kg)", "spheres", "relative density at the end (%)"], rd_rows)
        if any(d < 0 for d in rd_values):
            r.text("Some spheres are looser than e_max's porosity (0.853 / 1.853 = 0.46): their relative densities are negative.")
            r.text("")
        if r.ci:
            r.text("The seed's e_max / e_min belong to its own 6-10 mm spheres; the CI chamber's are 10-16 mm.")
            r.text("")
    else:
        r.text("The scene has no measurement spheres: no Table 4.")
        r.text("")

    # trends: displacement falls with depth (each mass); the heavier module settles more
    for (m,), cs in groups:
        means = [mean_sd([c[col] for c in cs])[0] for _, col in depths]
        falls = all(a > b for a, b in zip(means, means[1:]))
        r.trend(f"{float(m):g} kg: displacement falls with depth", falls,
                ", ".join(f"{d:g} mm: {1e3 * v:.2f} mm" for (d, _), v in zip(depths, means)))
    if 3.64 in surface and 5.46 in surface:
        a, b = mean_sd(surface[3.64])[0], mean_sd(surface[5.46])[0]
        # paired by bed (scene.seed): the heavier module settles more on every bed
        by_seed = {float(m): {c.value("scene.seed"): c[depths[0][1]] for c in cs} for (m,), cs in groups}
        pairs = [by_seed[5.46][k] - by_seed[3.64][k] for k in by_seed[5.46] if k in by_seed[3.64]]
        agree = sum(d > 0 for d in pairs)
        r.trend("the heavier module (5.46 kg) settles more than the 3.64 kg one", bool(pairs) and agree == len(pairs),
                f"surface {fmt_ms(surface[5.46], 1e3)} mm against {fmt_ms(surface[3.64], 1e3)} mm; {agree} of {len(pairs)} beds agree")
    r.simplify("The measurement spheres average the porosity of the particles' volume inside each sphere (core/measurements.hpp); the "
               "paper's 60 spheres M1-M60 are placed in its Fig. 5 only, so rollerdem's sit in rows on the lane's centre line.")
    walls = [c["wall_seconds"] for _, cs in groups for c in cs]
    r.text(f"Run time: {sum(walls):.0f} s of case wall time over {len(walls)} cases ({passes} passes each).")
    r.text("")
    return "seed 004: impact roller module, Tables 3 and 4, Figs. 6 and 13"


# ---------------------------------------------------------------------------------------------------- seed 003
VF_KEY = "particles[0].mixture.volume_fraction"


def _roundtrip_porosity(case):
    """Mean [layers] porosity when the roller is placed and after each roundtrip (every second pass)."""
    passes, mean, _ = _layers_by_pass(case)
    return mean[::2]


def _series_figure(r, study, key, label, name, caption, unit=""):
    """Final porosity against one axis (mean over beds and the other axes' groups drawn as lines)."""
    groups = study.groups(key, *[a for a in study.cases[0].axes if a not in (key, "scene.seed")]) if study.cases else []
    lines = {}
    for vals, cs in groups:
        finals = [_roundtrip_porosity(c)[-1] for c in cs]
        lines.setdefault(vals[1:], []).append((float(vals[0]), mean_sd(finals)[0], mean_sd(finals)[1]))
    if not lines:
        return {}
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for other, pts in lines.items():
        pts.sort()
        ax.errorbar([p[0] for p in pts], [p[1] for p in pts], yerr=[0 if math.isnan(p[2]) else p[2] for p in pts], marker="o", capsize=3,
                    label=", ".join(other) if other else None)
    ax.set_xlabel(f"{label}{' (' + unit + ')' if unit else ''}")
    ax.set_ylabel("porosity after the last roundtrip")
    if any(lines.keys()):
        ax.legend(fontsize=7)
    r.figure(fig, name, caption)
    return lines


def seed003(r):
    st = r.study("roundtrips")
    vf_groups = st.groups(VF_KEY) if st and st.cases and VF_KEY in st.cases[0].axes else [(("0.2",), [c for c in st.cases if c.complete])]
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    rows = []
    for (vf,), cs in vf_groups:
        curves = [_roundtrip_porosity(c) for c in cs]
        if not curves:
            continue
        n = min(len(c) for c in curves)
        mean = np.mean([c[:n] for c in curves], axis=0)
        ax.plot(range(n), mean, marker="o", label=f"VF {100 * float(vf):g} %")
        rows.append([f"{100 * float(vf):g}", fmt_ms([c[0] for c in curves]), fmt_ms([c[n - 1] for c in curves]),
                     " / ".join(f"{a - b:.4f}" for a, b in zip(mean, mean[1:]))])
        if len(vf_groups) == 1 or abs(float(vf) - 0.2) < 1e-9:
            drops = [a - b for a, b in zip(mean, mean[1:])]
            r.trend(f"VF {100 * float(vf):g} %: porosity falls with every roundtrip", all(d > 0 for d in drops),
                    "porosity " + " -> ".join(f"{v:.4f}" for v in mean))
            r.trend(f"VF {100 * float(vf):g} %: by shrinking increments", all(a > b for a, b in zip(drops, drops[1:])),
                    "decrease per roundtrip " + ", ".join(f"{d:.4f}" for d in drops))
        tops = [_layers_by_pass(c, top=True)[::2] for c in cs]
        n = min(len(t) for t in tops)
        top = np.mean([t[:n] for t in tops], axis=0)
        drops = top[:-1] - top[1:]
        r.trend(f"VF {100 * float(vf):g} %: the surface settles with every roundtrip, by shrinking increments",
                all(d > 0 for d in drops) and all(a > b for a, b in zip(drops, drops[1:])),
                "settlement per roundtrip " + ", ".join(f"{1e3 * d:.1f} mm" for d in drops))
    ax.set_xlabel("roundtrips")
    ax.set_ylabel("porosity ([layers] mean)")
    ax.legend(fontsize=8)
    r.figure(fig, "fig5_porosity_by_roundtrip.png", "Fig. 5: porosity against roundtrips (rollerdem; the paper's curves are captions only)")
    r.text("## Porosity over the roundtrips")
    r.text("")
    r.table(["rubber VF (%)", "porosity at placement", "after the last roundtrip", "decrease per roundtrip"], rows)
    r.text("The paper: the first and second roundtrips reduce the porosity noticeably, the effect slowing from the third; about 10 cm "
           "settlement after five roundtrips, influence depth 0.3-0.4 m (Fig. 4). Table 1's initial porosities 0.165-0.181.")
    r.text("")

    fr = r.study("frequency")
    if fr and fr.cases:
        lines = _series_figure(r, fr, "roller.frequency", "frequency", "fig6_porosity_by_frequency.png",
                               "Figs. 5-6: porosity after five roundtrips against frequency, per rubber fraction", "Hz")
        rows = []
        for other, pts in lines.items():
            best = min(pts, key=lambda p: p[1])
            rows.append([", ".join(other), f"{best[0]:g} Hz", f"{best[1]:.4f}"])
        r.text("## Optimum frequency per rubber fraction (the paper: 30 Hz at VF 0 %, rising to 35 Hz with rubber; VF 20 % the best mix; "
               "at VF 20 %: 0.122 at 35 Hz, 0.128 at 25 Hz)")
        r.text("")
        r.table(["group", "optimum", "porosity there"], rows)
    for name, key, label, unit, fig_name in (("velocity", "roller.velocity", "rolling velocity", "m/s", "fig7_porosity_by_velocity.png"),
                                             ("mass", "roller.mass", "roller mass", "kg", "fig8_porosity_by_mass.png")):
        s = r.study(name)
        if s and s.cases:
            _series_figure(r, s, key, label, fig_name, f"Fig. {fig_name[3]}: porosity after five roundtrips against {label} at VF 20 %", unit)
    r.simplify("Seed 003 gives no eccentric moment: the drum uses seed 001's 7.38 kg m (the same 1.52 m drum). Table 3's masses "
               "(a 2.13 m roller) are applied per metre of model thickness as given, not scaled by width (seed 000 scales them).")
    if r.ci:
        r.simplify("CI variant: three roundtrips over 0.6 m at 2 m/s instead of five over the bed at the paper's speed, one bed.")
    return "seed 003: rubber-sand mixtures, porosity against roundtrips, frequency, rubber fraction, velocity and mass"


# ---------------------------------------------------------------------------------------------------- seed 002
def _scene(case):
    import tomllib

    with open(case.dir + "/scene.toml", "rb") as f:
        return tomllib.load(f)


def _circles(scene):
    """Every [[measure]] circle: (name, index, x, y, radius)."""
    out = []
    for m in scene.get("measure", []):
        a, b, n = m["from"], m["to"], int(m.get("count", 1))
        for k in range(n):
            s = k / (n - 1) if n > 1 else 0.0
            out.append((m["name"], k, a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), m["radius"]))
    return out


def _stress_harmonics(case):
    """Under the vibration point: each circle's vertical and horizontal stress at the excitation frequency over the
    vibration's last 3/4 (the first quarter is the transient): [(height, amplitude_yy, lag_yy, amplitude_xx)], the
    lag of its peak behind the excitation force's (s), shallowest first."""
    sc = _scene(case)
    f = float(sc["roller"]["frequency"])
    xv = float(sc["roller"].get("vibration_x", sc["roller"]["x_start"]))
    mach = case.series("machine")
    reg = case.series("regions")
    on = np.nonzero(np.abs(mach["excitation"]) > 0)[0]
    if len(on) < 10:
        return [], f
    t0, t1 = mach["time"][on[0]], mach["time"][on[-1]]
    t0 += 0.25 * (t1 - t0)
    wm = (mach["time"] >= t0) & (mach["time"] <= t1)
    _, phase_force = harmonic(mach["time"][wm], mach["excitation"][wm], f)
    wr = (reg["time"] >= t0) & (reg["time"] <= t1)
    t = reg["time"][wr]
    circles = _circles(sc)
    dx = min(abs(c[2] - xv) for c in circles)
    out = []
    for name, k, x, y, rad in circles:
        if abs(abs(x - xv) - dx) > 1e-9:
            continue
        a_yy, ph_yy = harmonic(t, reg[f"{name}_{k}_syy"][wr], f)
        a_xx, _ = harmonic(t, reg[f"{name}_{k}_sxx"][wr], f)
        lag = ((ph_yy - phase_force) % (2 * math.pi)) / (2 * math.pi * f)
        out.append((y, a_yy, lag, a_xx, f"{name}_{k}"))
    out.sort(key=lambda c: -c[0])
    # the lag is known modulo a period: unwrap down the column, each circle within half a period of the one above
    # it (the nearest choice, so that a lag falling with depth shows as one)
    period = 1.0 / f
    for i in range(1, len(out)):
        lag = out[i][2]
        while lag < out[i - 1][2] - 0.5 * period:
            lag += period
        while lag > out[i - 1][2] + 0.5 * period:
            lag -= period
        out[i] = out[i][:2] + (lag,) + out[i][3:]
    return out, f


def seed002(r):
    names = [n for n in ("vibration", "coarse", "table2") if r.study(n) and r.study(n).cases]
    amplitudes = {}
    for name in names:
        st = r.study(name)
        per_bed = [(_stress_harmonics(c), c) for c in st.cases if c.complete]
        per_bed = [(h, c) for (h, f), c in per_bed if h]
        if not per_bed:
            continue
        f = _stress_harmonics(per_bed[0][1])[1]
        n = min(len(h) for h, _ in per_bed)
        rows = []
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(8.4, 3.8))
        heights = [per_bed[0][0][i][0] for i in range(n)]
        amp = [[h[i][1] for h, _ in per_bed] for i in range(n)]
        lag = [[h[i][2] for h, _ in per_bed] for i in range(n)]
        axx = [[h[i][3] for h, _ in per_bed] for i in range(n)]
        for i in range(n):
            rows.append([per_bed[0][0][i][4], f"{heights[i]:.3f}", fmt_ms(amp[i], 1e-3), fmt_ms(axx[i], 1e-3), fmt_ms(lag[i], 1e3)])
        amplitudes[name] = {per_bed[0][0][i][4]: mean_sd(amp[i])[0] for i in range(n)}
        a1.errorbar([mean_sd(a)[0] / 1e3 for a in amp], heights, xerr=[0 if math.isnan(mean_sd(a)[1]) else mean_sd(a)[1] / 1e3 for a in amp],
                    marker="o", label="vertical")
        a1.errorbar([mean_sd(a)[0] / 1e3 for a in axx], heights, marker="s", label="horizontal")
        a1.set_xlabel(f"stress amplitude at {f:g} Hz (kPa)")
        a1.set_ylabel("circle height above the base (m)")
        a1.legend(fontsize=8)
        a2.plot([1e3 * mean_sd(l)[0] for l in lag], heights, marker="o")
        a2.set_xlabel("lag of the vertical stress peak behind the force (ms)")
        r.figure(fig, f"figs7-13_{name}_stress_by_depth.png", f"Figs. 7-13 ({name}): amplitude and lag of the circles' stress under "
                 "the vibration point against height (rollerdem; the paper's histories are captions only)")
        r.text(f"## Stress under the vibration point ({name}: {st.about})")
        r.text("")
        r.table(["circle", "height (m)", "vertical amplitude (kPa)", "horizontal amplitude (kPa)", "lag (ms)"], rows)
        m_amp = [mean_sd(a)[0] for a in amp]
        m_lag = [mean_sd(l)[0] for l in lag]
        r.trend(f"{name}: the peak's lag grows with depth", all(a < b for a, b in zip(m_lag, m_lag[1:])),
                ", ".join(f"{h:.2f} m: {1e3 * v:.2f} ms" for h, v in zip(heights, m_lag)))
        r.trend(f"{name}: the vertical amplitude falls with depth", all(a > b for a, b in zip(m_amp, m_amp[1:])),
                ", ".join(f"{h:.2f} m: {v / 1e3:.1f} kPa" for h, v in zip(heights, m_amp)))
        rx = [mean_sd(a)[0] for a in axx]
        if m_amp[0] > 0 and rx[0] > 0:
            r.text(f"Deepest over shallowest amplitude: vertical {m_amp[-1] / m_amp[0]:.2f}, horizontal {rx[-1] / rx[0]:.2f} (the paper: "
                   "horizontal stress reaches farther than vertical).")
            r.text("")
    if "coarse" in amplitudes and "table2" in amplitudes:
        rows = []
        for k, (y, name) in enumerate(zip((0.45, 0.35, 0.25, 0.15, 0.05), ("h45_2", "h35_2", "h25_2", "h15_2", "h05_2"))):
            a, b = amplitudes["coarse"].get(name, math.nan), amplitudes["table2"].get(name, math.nan)
            rows.append([11 + k, f"{y:.2f}", f"{a / 1e3:.2f}", f"{b / 1e3:.2f}", f"{100 * (a - b) / b:+.1f} %" if b else "n/a"])
        r.text("## The coarser gradation against Table 2: vertical stress amplitude at circles 11-15 (x = 2.0 m)")
        r.text("")
        r.table(["circle", "y (m)", "coarse (kPa)", "Table 2 (kPa)", "difference"], rows)
    cal = [c for c in r.meta.get("commands", []) if c.get("verb") == "calibrate"]
    if cal:
        r.text(f"Fig. 5 (the biaxial calibration): `rollerdem calibrate apps/scenes/{cal[0]['scene']}` in {cal[0]['dir']}/ (exit {cal[0]['exit']}): "
               "its curves and friction angles are there (curves.csv, tests.csv, PNG).")
        r.text("")
    r.simplify("Lags are the phase of each circle's vertical stress at the excitation frequency behind the excitation force's, over the "
               "vibration's last three quarters, unwrapped down the column; amplitudes are that harmonic's (least squares with a drift).")
    return "seed 002: single-point vibration, stress histories at the measurement circles"


# ---------------------------------------------------------------------------------------------------- seed 001
# Figs. 8-11 as the text gives them: per layer, the best frequencies and porosities, and the worst
SEED001_LAYERS = {
    "upper": "from 0.181 (peak about 0.20); best 0.171 at 22 Hz, 0.174 at 15 Hz; above 0.181 at 17 Hz",
    "middle": "best 0.167 at 15 and 28 Hz; worst at 11 and 17 Hz",
    "bottom": "best 0.170 at 15, 25 and 35 Hz; worst at 17 Hz",
}
SEED001_VELOCITY_MIDDLE = {0.5: 0.171, 1.0: 0.167, 2.0: 0.164, 4.0: 0.153}  # 'within the same operation time'


def _compaction(case):
    """Porosity at placement minus at the end ([layers] mean): positive when the bed compacted."""
    _, mean, _ = _layers_by_pass(case)
    return mean[0] - mean[-1]


def _band_names(n):
    return ["bottom", "middle", "upper"] if n == 3 else [f"band {k}" for k in range(n)]


def seed001(r):
    fr = r.study("frequency")
    if fr and fr.cases:
        groups = sorted(((float(v[0]), cs) for v, cs in fr.groups("roller.frequency")), key=lambda g: g[0])
        freqs = [g[0] for g in groups]
        finals = []
        for f, cs in groups:
            per = [_layers_by_pass(c)[2][-1] for c in cs]
            finals.append(np.mean(per, axis=0))
        finals = np.array(finals)
        names = _band_names(finals.shape[1])
        fig, ax = plt.subplots(figsize=(6.2, 4.0))
        for b in range(finals.shape[1]):
            ax.plot(freqs, finals[:, b], marker="o", label=names[b])
        ax.plot(freqs, finals.mean(axis=1), marker="s", color="k", label="mean")
        ax.set_xlabel("excitation frequency (Hz)")
        ax.set_ylabel("porosity after one roundtrip")
        ax.legend(fontsize=8)
        r.figure(fig, "figs8-11_porosity_by_frequency.png", "Figs. 8-11: porosity per layer after one roundtrip against frequency (rollerdem; "
                 "the paper's curves are captions only)")
        settle = [mean_sd([-(c["final_top"] - _layers_by_pass(c, top=True)[0]) for c in cs])[0] for f, cs in groups]
        fig, ax = plt.subplots(figsize=(6.0, 3.8))
        ax.plot(freqs, [1e3 * s for s in settle], marker="o", label="rollerdem")
        ax.axhline(20, color="gray", ls="--", label="seed 001 simulated (about 2 cm)")
        ax.axhline(12, color="k", ls=":", label="seed 001 measured (1.2 cm)")
        ax.set_xlabel("excitation frequency (Hz)")
        ax.set_ylabel("settlement after one roundtrip (mm)")
        ax.legend(fontsize=8)
        r.figure(fig, "fig7_settlement_by_frequency.png", "Fig. 7: settlement of the [layers] top after one roundtrip against frequency")
        rows = []
        ks = []
        for (f, cs), fin, s in zip(groups, finals, settle):
            k = mean_sd([c["k_s"] for c in cs])[0]
            ks.append(k)
            rows.append([f"{f:g}"] + [f"{v:.4f}" for v in fin] + [f"{1e3 * s:.1f}", f"{k:.3g}", fmt_ms([c["cmv"] for c in cs])])
        r.text("## Porosity per layer and settlement after one roundtrip, by frequency")
        r.text("")
        r.table(["f (Hz)"] + names + ["settlement (mm)", "k_s (N/m per m)", "CMV"], rows)
        for n in ("upper", "middle", "bottom"):
            r.text(f"- paper, {n} layer: {SEED001_LAYERS[n]}")
        r.text("- paper, settlement after one roundtrip (Fig. 7): about 2 cm simulated, 1.2 cm measured")
        r.text("")
        # the drum-bed resonance from the roller-measured stiffness: f_r = sqrt(k_s / m_drum) / (2 pi)
        m_drum = float(_scene(groups[0][1][0])["roller"]["mass"])
        kv = [k for k in ks if k > 0 and not math.isnan(k)]
        if kv:
            k_med = float(np.median(kv))
            f_res = math.sqrt(k_med / m_drum) / (2 * math.pi)
            i_worst = int(np.argmax(finals.mean(axis=1)))
            worst = freqs[i_worst]
            i_res = int(np.argmin([abs(f - f_res) for f in freqs]))
            near = abs(i_worst - i_res) <= 1  # at the sampled frequency nearest the resonance, or its neighbour
            r.trend("the porosity maximum sits at the CI bed's own drum-bed resonance", near,
                    f"worst {worst:g} Hz, nearest sample to the resonance {freqs[i_res]:g} Hz; resonance sqrt(k_s / m_drum) / 2 pi = {f_res:.1f} Hz (median k_s {k_med:.3g} N/m per m, drum "
                    f"{m_drum:g} kg per m); the paper's 17 Hz belongs to its bed")
    for name, what in (("velocity_time", "within the same operation time"), ("velocity_pass", "after one roundtrip"), ("velocity", "over 10 s")):
        st = r.study(name)
        if not st or not st.cases:
            continue
        groups = sorted(((float(v[0]), cs) for v, cs in st.groups("roller.velocity")), key=lambda g: g[0])
        comp = [(v, mean_sd([_compaction(c) for c in cs])[0], np.mean([_layers_by_pass(c)[2][-1] for c in cs], axis=0),
                 fmt_ms([_compaction(c) for c in cs])) for v, cs in groups]
        names = _band_names(len(comp[0][2]))
        rows = [[f"{v:g}", spread] + [f"{p:.4f}" for p in fin] + [f"{SEED001_VELOCITY_MIDDLE.get(v, math.nan):.3f}" if name != "velocity_pass" else "-"]
                for v, c, fin, spread in comp]
        r.text(f"## Velocity, {what}")
        r.text("")
        r.table(["v (m/s)", "porosity decrease"] + [f"{n} porosity" for n in names] + ["paper, middle layer"], rows)
        if name != "velocity_pass":
            r.text("The paper's middle layer gives two orderings: 0.162/0.167/0.169/0.171 for 0.5/1/2/4 m/s and, 'within the same "
                   "operation time', 0.171/0.167/0.164/0.153 (faster is better at equal time): rollerdem is compared with the second.")
            r.text("")
        fig, ax = plt.subplots(figsize=(5.6, 3.8))
        ax.plot([c[0] for c in comp], [c[1] for c in comp], marker="o")
        ax.set_xlabel("rolling velocity (m/s)")
        ax.set_ylabel("porosity decrease ([layers] mean)")
        r.figure(fig, f"figs12-14_{name}.png", f"Figs. 12-14: compaction against velocity, {what} (rollerdem)")
        if len(comp) >= 2:
            slow, fast = comp[0], comp[-1]
            # paired by bed (scene.seed): the trend holds when the better setting compacts more on every bed, and
            # compacts at all
            by_seed = {v: {c.value("scene.seed"): _compaction(c) for c in cs} for v, cs in groups}
            better, worse = (slow[0], fast[0]) if name == "velocity_pass" else (fast[0], slow[0])
            pairs = [by_seed[better][k] - by_seed[worse][k] for k in by_seed[better] if k in by_seed[worse]]
            agree = sum(d > 0 for d in pairs)
            ok = bool(pairs) and agree == len(pairs) and mean_sd([by_seed[better][k] for k in by_seed[better]])[0] > 0
            detail = f"decrease {slow[3]} at {slow[0]:g} m/s, {fast[3]} at {fast[0]:g} m/s; {agree} of {len(pairs)} beds agree"
            if name == "velocity_pass":
                r.trend("per roundtrip, slower rolling compacts more", ok, detail)
            else:
                r.trend("at equal time, faster rolling compacts more", ok, detail)
    rt = r.study("roundtrips")
    if rt and rt.cases:
        cs = [c for c in rt.cases if c.complete]
        if cs:
            c = cs[0]
            pl = c.series("pass_layers")
            fig, ax = plt.subplots(figsize=(6.0, 3.8))
            ax.plot(np.arange(1, len(pl["top"]) + 1) / 2, 1e3 * (pl["top"] - _layers_by_pass(c, top=True)[0]), marker="o")
            ax.set_xlabel("roundtrips")
            ax.set_ylabel("surface change (mm)")
            r.figure(fig, "fig5_surface_by_roundtrip.png", "Fig. 5: the [layers] top over the roundtrips (rollerdem)")
            lay = c.series("layers")
            t0 = _run_start(c)
            p = c.series("passes")
            t1 = float(p["t_end"][1]) if len(p["t_end"]) > 1 else lay["time"][-1]
            w = (lay["time"] >= t0) & (lay["time"] <= t1)
            fig, ax = plt.subplots(figsize=(6.0, 3.8))
            for b, n in enumerate(_band_names(3)):
                ax.plot(lay["time"][w] - t0, lay[f"band{b}_porosity"][w], label=n)
            ax.set_xlabel("time since the roller's placement (s)")
            ax.set_ylabel("porosity")
            ax.legend(fontsize=8)
            r.figure(fig, "fig6_porosity_one_roundtrip.png", "Fig. 6: porosity of the three layers along the first roundtrip (rollerdem)")
    r.simplify("Porosities are those of the scene's three [layers] bands (bottom, middle, upper) under the lane's middle, with the moving "
               "top; the paper's come from its circles' rows.")
    if r.ci:
        r.simplify("CI variant: clump grains of 16-48 mm, E* softened to 10 MPa, a 0.5 m drum scaled by area; roundtrips over 0.5 m; the bed "
                   "placed looser than the scene's (porosity about 0.28 under the lane, the paper's 0.18: the scene's dense bed dilates under "
                   "the drum); the frequency sweep rolls at 1 m/s (the paper does not state its speed).")
    else:
        r.simplify("The frequency sweep rolls at 1 m/s (the paper does not state its speed).")
    return "seed 001: vibratory roller on gravel, frequency and velocity series"



# ---------------------------------------------------------------------------------------------------- seed 000
SEED000_BG = {"case_a": (11.34, 10.6), "case_b": (13.02, 9.3), "case_c": (13.7, None)}  # B_g (%): simulated, field


def seed000(r):
    rows_bg = []
    for name in ("case_a", "case_b", "case_c"):
        st = r.study(name)
        if not st or not st.cases:
            continue
        cs = [c for c in st.cases if c.complete]
        if not cs:
            continue
        c = cs[0]
        # Figs. 14 and 19: relative settlement ratio per pass (eq. 10), surface layer
        rs = c.series("relative_settlement")
        if rs:
            cols = sorted(k for k in rs if k.startswith("rsr_"))
            fig, ax = plt.subplots(figsize=(5.6, 3.8))
            for k in cols:
                ax.plot(rs["passes"], 100 * rs[k], marker="o", label=k[4:])
            ax.set_xlabel("pass")
            ax.set_ylabel("relative settlement ratio (%)")
            ax.legend(fontsize=8)
            r.figure(fig, f"fig14_19_rsr_{name}.png", f"Figs. 14/19 ({name}): relative settlement ratio per pass, eq. 10 (rollerdem; the text gives no field values)")
        st_pass = c.series("settlement")
        if st_pass and len(st_pass.get("passes", [])) > 1:
            done = st_pass["passes"] > 0  # (a row at the roller's placement, pass 0, when the series has one)
            s0 = st_pass[sorted(k for k in st_pass if k.startswith("settlement_"))[0]][done]
            inc = np.diff(np.concatenate([[0.0], s0]))
            r.trend(f"{name}: each pass settles less than the one before", all(a > b for a, b in zip(inc, inc[1:])),
                    "increments " + ", ".join(f"{1e3 * v:.1f} mm" for v in inc))
        # Figs. 18 and 21: porosity of the upper and lower halves
        _, mean, per_band = _layers_by_pass(c)
        if per_band.shape[1] == 2:
            fig, ax = plt.subplots(figsize=(5.6, 3.8))
            ax.plot(range(len(per_band)), per_band[:, 1], marker="o", label="upper half")
            ax.plot(range(len(per_band)), per_band[:, 0], marker="s", label="lower half")
            ax.set_xlabel("pass")
            ax.set_ylabel("porosity")
            ax.legend(fontsize=8)
            r.figure(fig, f"fig18_21_porosity_{name}.png", f"Figs. 18/21 ({name}): porosity of the upper and lower halves with the moving top")
            du, dl = per_band[0, 1] - per_band[-1, 1], per_band[0, 0] - per_band[-1, 0]
            r.trend(f"{name}: the upper half's porosity falls more than the lower half's", du > dl,
                    f"upper {per_band[0, 1]:.4f} -> {per_band[-1, 1]:.4f}, lower {per_band[0, 0]:.4f} -> {per_band[-1, 0]:.4f}")
        # Figs. 15, 16, 20: cracks and B_g, with breakable grains
        cracks = c.series("cracks")
        bg = [x["breakage_ratio"] for x in cs]
        sim, field = SEED000_BG[name]
        rows_bg.append([name, f"{sim:.2f}", f"{field:.1f}" if field else "-", fmt_ms(bg) if not all(math.isnan(v) for v in bg) else "no bonds in this scene"])
        if cracks and len(cracks.get("time", [])):
            lay = c.series("layers")
            mid = 0.5 * float(lay["top"][_row_at(lay, _run_start(c))]) if lay else np.median(cracks["y"])
            t0 = _run_start(c)
            run = cracks["time"] >= t0
            up = int(np.sum(run & (cracks["y"] >= mid)))
            lo = int(np.sum(run & (cracks["y"] < mid)))
            r.trend(f"{name}: more cracks in the upper half than in the lower", up > lo, f"{up} upper, {lo} lower (during the passes)")
            fig, ax = plt.subplots(figsize=(8.0, 3.0))
            ax.scatter(cracks["x"][run], cracks["y"][run], s=4, c=np.where(cracks["mode"][run] > 0.5, "tab:red", "tab:blue"))
            dom = _scene(c)["domain"]
            ax.set_xlim(dom["lo"][0], dom["hi"][0])
            ax.set_ylim(0.0, 1.1 * float(np.max(lay["top"])) if lay else None)
            if lay:
                ax.axhline(mid, color="gray", ls=":", lw=0.8)
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
            ax.set_aspect("equal")
            r.figure(fig, f"fig15_cracks_{name}.png", f"Fig. 15 ({name}): bonds broken during the passes, tension blue, shear red")
            # B_g after each pass: the bonds broken by each pass's end (the fragments' PSD only exists at the end)
            p = c.series("passes")
            counts = [int(np.sum(run & (cracks["time"] <= te))) for te in p["t_end"]]
            r.trend(f"{name}: breakage grows with passes (bonds broken by each pass's end)", all(a < b for a, b in zip(counts, counts[1:])),
                    ", ".join(str(n) for n in counts))
            frag = c.series("fragments")
            if frag and len(frag.get("stage", [])):
                fig, ax = plt.subplots(figsize=(5.8, 3.8))
                for stage, label in ((0, "before (grains as meshed)"), (1, "after the passes")):
                    w = frag["stage"] == stage
                    order = np.argsort(frag["feret_min"][w])
                    size, mass = frag["feret_min"][w][order], frag["mass"][w][order]
                    ax.step(1e3 * size, 100 * np.cumsum(mass) / np.sum(mass), where="post", label=label)
                ax.set_xscale("log")
                ax.set_xlabel("fragment size, least caliper width (mm)")
                ax.set_ylabel("% passing by mass")
                ax.legend(fontsize=8)
                r.figure(fig, f"fig16_20_psd_{name}.png", f"Figs. 16/20 ({name}): particle size distribution by mass before and after the passes (one triangle is the smallest "
                         "possible fragment)")
            bg_mean = mean_sd(bg)[0]
            r.trend(f"{name}: B_g after the passes within (0, 20) %", 0.0 < bg_mean < 20.0, f"B_g {bg_mean:.2f} %")
        elif r.ci:
            r.text(f"{name}: this CI bed has no bonds, so its cracks, PSD and B_g (Figs. 15, 16, 20) are not evaluated here.")
            r.text("")
    r.text("## Marsal's breakage ratio B_g (sieves 800, 400, 200, 100, 60, 40, 20, 10, 5 mm and the pan; fragments by smallest width)")
    r.text("")
    r.table(["case", "seed 000 simulated (%)", "seed 000 field (%)", "rollerdem (%)"], rows_bg)
    r.text("The seed: case A 11.34 % simulated, 10.6 % field; case B 13.02 % and 9.3 %; case C 13.7 % simulated.")
    r.text("")
    r.simplify("Breakage per pass is counted as the bonds broken by each pass's end (the fragments' PSD and B_g are written at the "
               "run's end only).")
    r.simplify("The drum-rockfill contact is Table 7's linear model (the seed gives none).")
    return "seed 000: rockfill under a vibratory roller, settlement, porosity, cracks and B_g"
