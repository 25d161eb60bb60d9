"""Parameter sweeps of the PBM over any flowsheet field, run on Dask, with one tidy table and a figure per outcome.

A sweep file (TOML)::

    base_case = "cfb-3"            # or base_config = "my_flowsheet.toml" (relative to the sweep file)
    mode = "grid"                  # every combination (default), or "zip": the i-th value of every field
    kernels = "kernels.json"       # optional kernel file (central values), relative to the sweep file
    [numerics]                     # optional: accuracy (default 0.005) or scheme, dt_s, n_classes, t_days
    t_days = 2.0
    [fields]                       # dotted paths into the flowsheet, each with its list of values
    "units.bed.u_jet" = [45.0, 55.0, 65.0]
    "units.cyclone.d_cyc" = [0.04, 0.05]
    "material.breakability" = [0.1, 1.0, 10.0]

A path is ``section.key`` (``simulation``, ``material``, ``gas``, ``initial_psd``, ``makeup``, ``kernels``, and
any other table the flowsheet format knows, such as model options), ``units.<name or type>.key`` or
``units[i].key``; short names: ``u_jet``, ``d_or`` (the bed), ``chi`` (``material.breakability``), ``inventory``
(``initial_psd.mass_kg``). A field the flowsheet format does not know is refused, naming it.
"""
from __future__ import annotations

import copy
import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.core.io import save_figure, write_csv, write_json
from labreduce.pbm import get_case, parse
from labreduce.pbm.config import TOP_KEYS, load_toml
from labreduce.studies.engine import run_tasks
from labreduce.studies.outcomes import SCALARS
from labreduce.studies.predict import numerics, run_sample, with_absolute_paths

ALIASES = {"u_jet": "units.bed.u_jet", "d_or": "units.bed.d_or", "chi": "material.breakability",
           "breakability": "material.breakability", "inventory": "initial_psd.mass_kg",
           "m_bed0": "initial_psd.mass_kg"}
SWEEP_KEYS = {"base_case", "base_config", "mode", "kernels", "numerics", "fields", "name"}
NUMERICS_KEYS = {"accuracy", "scheme", "dt_s", "n_classes", "t_days"}
SCHEDULED = {"u_jet", "d_or", "q_pb"}  # bed fields a schedule overrides


def _unit(raw: dict, sel: str, path: str) -> dict:
    units = raw.get("units") or []
    m = re.fullmatch(r"\[(\d+)\]", sel)
    if m:
        i = int(m.group(1))
        if i < len(units):
            return units[i]
    else:
        for u in units:
            if u.get("name") == sel:
                return u
        for u in units:
            if u.get("type") == sel:
                return u
    raise InputError(f"sweep field '{path}' does not exist: no unit '{sel}' in the flowsheet", field=path,
                     expected="units.<name or type>.key or units[i].key, units: "
                     + ", ".join(str(u.get("name", u.get("type"))) for u in units))


def set_field(raw: dict, path: str, value) -> dict:
    """A copy of the flowsheet mapping ``raw`` with field ``path`` set to ``value`` (validated: InputError naming
    the field when the flowsheet format does not know it or refuses the value)."""
    full = ALIASES.get(path, path)
    out = copy.deepcopy(raw)
    m = re.fullmatch(r"units(?:\.([^.\[\]]+)|(\[\d+\]))\.([^.]+)", full)
    if m:
        u = _unit(out, m.group(1) or m.group(2), path)
        key = m.group(3)
        if u.get("type") == "bed" and key in SCHEDULED and out.get("schedule"):
            raise InputError(f"sweep field '{path}': the flowsheet has a schedule, which sets {key} per segment",
                             field=path, expected="a flowsheet without [[schedule]] for this field")
        u[key] = value
    else:
        parts = full.split(".")
        if len(parts) == 1 and parts[0] in TOP_KEYS and parts[0] not in ("units", "schedule"):
            out[parts[0]] = value
        elif len(parts) == 2 and parts[0] not in ("units", "schedule"):
            sec = out.setdefault(parts[0], {})
            if not isinstance(sec, dict):
                raise InputError(f"sweep field '{path}' does not exist", field=path)
            sec[parts[1]] = value
        else:
            raise InputError(f"sweep field '{path}' does not exist", field=path,
                             expected="section.key, units.<name>.key, units[i].key or one of "
                             + ", ".join(sorted(ALIASES)))
    try:
        parse(out)
    except InputError as e:
        word = "does not exist" if str(e.message).startswith("unknown") else f"cannot take the value {value!r}"
        raise InputError(f"sweep field '{path}' {word}: {e.message}", field=path, expected=e.expected,
                         got=e.got) from None
    return out


@dataclass
class SweepSpec:
    """A parsed sweep file: the base flowsheet, the fields and their values, the points."""

    name: str
    base: dict
    fields: dict
    mode: str
    numerics: dict
    kernels_path: Path | None = None

    def points(self) -> list[dict]:
        names = list(self.fields)
        if self.mode == "zip":
            return [dict(zip(names, vals)) for vals in zip(*self.fields.values())]
        return [dict(zip(names, vals)) for vals in itertools.product(*self.fields.values())]

    def configs(self) -> list[dict]:
        out = []
        for p in self.points():
            raw = self.base
            for f, v in p.items():
                raw = set_field(raw, f, v)
            out.append(raw)
        return out


def load_sweep(path) -> SweepSpec:
    """Read and check a sweep file (InputError naming the file and the field)."""
    path = Path(path)
    doc = load_toml(path)
    try:
        return _spec(doc, path)
    except InputError as e:
        raise e.located(file=path) from None


def _spec(doc: dict, path: Path) -> SweepSpec:
    for k in doc:
        if k not in SWEEP_KEYS:
            raise InputError(f"unknown key '{k}' in the sweep file", field=k, expected=", ".join(sorted(SWEEP_KEYS)))
    if ("base_case" in doc) == ("base_config" in doc):
        raise InputError("give exactly one of base_case or base_config", field="base_case")
    if "base_case" in doc:
        base = get_case(doc["base_case"])
    else:
        cfg_path = (path.parent / doc["base_config"]).resolve()
        base = with_absolute_paths(load_toml(cfg_path), cfg_path)
    parse(base)
    mode = doc.get("mode", "grid")
    if mode not in ("grid", "zip"):
        raise InputError("unknown sweep mode", field="mode", got=mode, expected="grid or zip")
    fields = doc.get("fields")
    if not isinstance(fields, dict) or not fields:
        raise InputError("the sweep needs a [fields] table of field = [values]", field="fields")
    for f, vals in fields.items():
        if not isinstance(vals, list) or not vals:
            raise InputError(f"sweep field '{f}' needs a non-empty list of values", field=f"fields.{f}", got=vals)
        set_field(base, f, vals[0])  # the field exists and takes a value: checked before anything runs
    if mode == "zip" and len({len(v) for v in fields.values()}) > 1:
        raise InputError("mode 'zip' needs the same number of values for every field", field="fields")
    num = doc.get("numerics", {}) or {}
    for k in num:
        if k not in NUMERICS_KEYS:
            raise InputError(f"unknown key '{k}'", field=f"numerics.{k}", expected=", ".join(sorted(NUMERICS_KEYS)))
    nm = numerics(base, accuracy=num.get("accuracy", 0.005), scheme=num.get("scheme"), dt=num.get("dt_s"),
                  classes=num.get("n_classes"), days=num.get("t_days"))
    kp = (path.parent / doc["kernels"]).resolve() if doc.get("kernels") else None
    spec = SweepSpec(str(doc.get("name", path.stem)), base, fields, mode, nm, kp)
    spec.configs()  # every point is a valid flowsheet
    return spec


@dataclass
class SweepResult:
    """Outcomes of every point of a sweep; ``table()`` is tidy (one row per point and outcome)."""

    name: str
    fields: list
    points: list
    records: list  # per point: outcome dict or None (failed twice)
    numerics: dict
    kernels: str
    failures: list = field(default_factory=list)
    retried: list = field(default_factory=list)
    engine: dict = field(default_factory=dict)
    flags: list = field(default_factory=list)

    def wide(self) -> pd.DataFrame:
        rows = []
        for i, (p, r) in enumerate(zip(self.points, self.records)):
            rows.append({"point": i, **p, "status": "ok" if r is not None else "failed",
                         **{k: (r[k] if r is not None else None) for k in SCALARS}})
        return pd.DataFrame(rows, columns=["point", *self.fields, "status", *SCALARS])

    def table(self) -> pd.DataFrame:
        """Tidy: point, the swept fields, outcome, value, unit (failed points have no value and status failed)."""
        w = self.wide()
        t = w.melt(id_vars=["point", *self.fields, "status"], value_vars=list(SCALARS), var_name="outcome")
        t["unit"] = t["outcome"].map({k: u for k, (u, _) in SCALARS.items()})
        return t.sort_values(["point", "outcome"], kind="stable").reset_index(drop=True)

    def to_json(self) -> dict:
        return {"sweep": self.name, "fields": self.fields, "points": len(self.points),
                "succeeded": sum(r is not None for r in self.records), "failed": self.failures,
                "retried": self.retried, "numerics": self.numerics, "kernels": self.kernels,
                "results": self.wide().to_dict(orient="records"), "engine": self.engine,
                "flags": [f.to_dict() for f in self.flags]}

    def report(self) -> str:
        w = self.wide()
        cols = ["point", *self.fields, "bed_d32_um", "bed_d43_um", "mass_lost_kg", "n_makeups", "loss_d32_um"]
        lines = [f"PBM sweep {self.name}: {len(self.points)} points over {', '.join(self.fields)} "
                 f"({self.numerics.get('scheme')} scheme, dt {self.numerics.get('dt_s')} s; kernels {self.kernels})",
                 w[cols].to_string(index=False, float_format=lambda v: f"{v:.5g}")]
        for f in self.failures:
            lines.append(f"  point {f['index']} FAILED twice: {f['errors'][-1]}")
        for r in self.retried:
            lines.append(f"  point {r['index']} succeeded on its retry (first attempt: {r['error']})")
        return "\n".join(lines)

    def figures(self) -> dict:
        """One figure per outcome: the outcome against the first swept field, one line per combination of the
        others."""
        import matplotlib  # heavy: loaded only when figures are drawn

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # heavy: loaded only when figures are drawn

        w = self.wide()
        x, others = self.fields[0], self.fields[1:]
        figs = {}
        for k, (unit, meaning) in SCALARS.items():
            fig, ax = plt.subplots(figsize=(6, 4))
            groups = w.groupby(others, sort=False) if others else [((), w)]
            for key, g in groups:
                key = key if isinstance(key, tuple) else (key,)
                lab = ", ".join(f"{o}={v}" for o, v in zip(others, key)) or None
                ax.plot(g[x].astype(float) if g[x].dtype != object else g[x].astype(str), g[k].astype(float),
                        "o-", label=lab)
            ax.set_xlabel(x)
            ax.set_ylabel(f"{meaning} [{unit}]")
            if others:
                ax.legend(fontsize=7)
            ax.grid(alpha=0.3)
            ax.set_title(f"sweep {self.name}")
            fig.tight_layout()
            figs[f"sweep_{k}"] = fig
        return figs

    def write(self, out, figures: bool = True) -> list[Path]:
        """``sweep.csv`` (tidy), ``sweep_wide.csv``, ``sweep.parquet`` when pyarrow is installed, ``sweep.json``,
        and (``figures``) ``sweep_<outcome>.png``."""
        import matplotlib.pyplot as plt  # heavy: loaded only when figures are drawn

        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        t = self.table()
        paths = [write_csv(out / "sweep.csv", t), write_csv(out / "sweep_wide.csv", self.wide()),
                 write_json(out / "sweep.json", self.to_json())]
        try:
            import pyarrow  # noqa: F401  optional: Parquet only when it is installed
        except ImportError:
            pass
        else:
            tmp = out / "sweep.parquet.tmp"
            t.astype({"status": str, "outcome": str, "unit": str}).to_parquet(tmp, index=False)
            tmp.replace(out / "sweep.parquet")
            paths.append(out / "sweep.parquet")
        for name, fig in (self.figures() if figures else {}).items():
            paths.append(save_figure(fig, out / f"{name}.png"))
            plt.close(fig)
        return paths


def run_sweep(spec: SweepSpec, kernels=None, *, kernel_source: str = "thesis", workers=None, scheduler=None,
              processes: bool = True, progress=None, client=None) -> SweepResult:
    """Run every point of ``spec`` (central kernel values ``kernels``: AttritionKernels or None) on Dask."""
    cfgs = spec.configs()
    payloads = [{"raw": raw, "numerics": spec.numerics, "kernels": kernels, "index": i, "source": kernel_source}
                for i, raw in enumerate(cfgs)]
    er = run_tasks(run_sample, payloads, workers=workers, scheduler=scheduler, processes=processes,
                   progress=progress, desc=f"sweep {spec.name}", client=client)
    flags = [Flag("failed_points", "sweep", f"{len(er.failures)} points failed twice: "
                  + ", ".join(str(f["index"]) for f in er.failures), "warning")] if er.failures else []
    return SweepResult(spec.name, list(spec.fields), spec.points(), er.results, spec.numerics, kernel_source,
                       er.failures, er.retried, er.engine, flags)
