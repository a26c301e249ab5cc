"""Study files: loading, layering (a partial file on the default study), the study's name, schema validation.

A study file (config/sweep.yaml, config/smoke.yaml, ...) is checked against the JSON schema
bandsim/schemas/study.schema.yaml, whose ``run:`` and ``resources:`` parts are generated from the
parameter tables (bandsim.params, bandsim.study.resources): every range is written once.

Layering (docs/study.md, "Partial configurations"): the configuration Snakemake gets with
``--configfile``/``--config`` is layered on ``base`` (default config/sweep.yaml; ``base: null`` for
none). Mappings ``run``, ``resources``, ``analysis``, ``adaptive`` and ``synthetic_engine`` merge
key by key; any other key replaces the base's; and a file that names another design (drum_lengths/contrasts, grid, runs) replaces
the base's design and seeds whole, so a study of named runs never inherits a product's lists.

The study's name (its folder results/<name>/) is the configuration's own ``name``, else the stem
of the last --configfile (config/endwalls.yaml -> endwalls), else the base's (config/sweep.yaml:
``default``): a file layered on the default study never writes into the default study's folder.
"""

from __future__ import annotations

import copy
import functools
import json
import re
from importlib.resources import files
from pathlib import Path

import yaml

from ..params import json_schema_properties, renamed_key_error
from . import resources as _resources

DEFAULT_STUDY = "config/sweep.yaml"
# the designs a study file can name (bandsim.study.design expands each); seeds go with any
DESIGNS = {"product": ("drum_lengths", "contrasts"), "grid": ("grid", "phase_axes"), "runs": ("runs",),
           "adaptive": ("design", "adaptive")}  # adaptive: the product's keys are its starting grid
MERGED_SECTIONS = ("run", "resources", "analysis", "adaptive", "synthetic_engine")
RUN_EXTRA_KEYS = ("analysis_window", "control")  # allowed in a named run besides the run parameters
# folders of results/ that other tools write: no study may take their name
RESERVED_NAMES = {
    "accuracy": "the accuracy studies, `snakemake accuracy`",
    "crosscheck": "benchmarks/lammps/crosscheck.py",
    "lammps": "benchmarks/lammps/",
}
NAME_PATTERN = "^[A-Za-z0-9][A-Za-z0-9_-]*$"
# keys a study file once had -> what replaced them (a clear error rather than two names for one thing)
RENAMED_KEYS = {"sweep": "grid"}


class StudyError(ValueError):
    """A study file that cannot run; the message names the key (and the run, for run values)."""


def default_schema_path() -> Path:
    """The study schema shipped in the package (bandsim/schemas/study.schema.yaml)."""
    return Path(str(files("bandsim") / "schemas" / "study.schema.yaml"))


@functools.lru_cache(maxsize=4)
def _schema_text(path: str) -> str:
    return Path(path).read_text()


def schema(schema_path=None) -> dict:
    """The complete study schema: the file's, with the generated run and resources parts."""
    s = yaml.safe_load(_schema_text(str(schema_path or default_schema_path())))
    run_props = json_schema_properties()
    s["properties"]["run"]["properties"] = run_props
    s["properties"]["resources"]["properties"] = _resources.schema_properties()
    named = {"type": "object", "additionalProperties": False,
             "properties": {**run_props, "analysis_window": {"$ref": "#/$defs/window"},
                            "control": {"type": "string", "description": "the named run that is this run's "
                                        "equal-friction control (the comparative oscillation measure)"}}}
    s["properties"]["runs"]["additionalProperties"] = named
    return s


def load_study_file(path) -> dict:
    """Parse a study YAML file into a dict (not yet validated)."""
    path = Path(path)
    if not path.is_file():
        raise StudyError(f"study file {str(path)!r} does not exist")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise StudyError(f"study file {str(path)!r} is not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise StudyError(f"study file {str(path)!r} must hold a mapping of keys to values")
    _check_renamed(data, str(path))
    return data


def _check_renamed(layer: dict, where: str) -> None:
    for old, new in RENAMED_KEYS.items():
        if old in layer:
            raise StudyError(f"invalid study config: {old}: (in {where}) is now called {new}: (the axes of a "
                             f"grid design, same content); rename the key")
    # a retired name of a run parameter, in run:, a named run or a grid axis
    sections = {"run": layer.get("run"), "grid": layer.get("grid")}
    runs = layer.get("runs")
    if isinstance(runs, dict):
        sections.update({f"runs.{name}": run for name, run in runs.items()})
    for section, keys in sections.items():
        for key in keys if isinstance(keys, dict) else ():
            if renamed_key_error(key):
                raise StudyError(f"invalid study config: {section}.{key}: (in {where}) "
                                 + renamed_key_error(key))


def _design_kinds(config: dict) -> set[str]:
    return {kind for kind, keys in DESIGNS.items() if any(k in config for k in keys)}


def merge(base: dict, over: dict) -> dict:
    """``over`` layered on ``base`` (the rules of the module docstring); neither is changed."""
    out = copy.deepcopy(base)
    kinds = _design_kinds(over)
    if kinds and kinds != _design_kinds(base):
        for keys in DESIGNS.values():
            for key in keys:
                if key not in over:
                    out.pop(key, None)
        if "seeds" not in over:
            out.pop("seeds", None)
    for key, value in over.items():
        if key == "base":
            continue
        if key in MERGED_SECTIONS and isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = {**out[key], **copy.deepcopy(value)}
        else:
            out[key] = copy.deepcopy(value)
    return out


def compose(overlay: dict, root=".", default_base: str | None = DEFAULT_STUDY,
            configfiles=()) -> tuple[dict, list[Path]]:
    """The study a configuration describes: ``overlay`` on its base files (resolved from ``root``).

    ``configfiles``: the files the overlay was read from (Snakemake's --configfile, in order); a
    study that names itself nowhere in the overlay takes the last one's stem as its ``name``.
    Returns (study dict with ``base: None``, the base files used, nearest first). A base file is
    layered on nothing unless it names its own ``base``."""
    overlay = json.loads(json.dumps(dict(overlay or {})))  # plain types, a copy
    _check_renamed(overlay, "the configuration")
    chain, used = [overlay], []
    base = overlay.get("base", default_base)
    while base is not None:
        if not isinstance(base, str):
            raise StudyError(f"invalid study config: base: {base!r} is not a path or null")
        path = (Path(root) / base).resolve()
        if path in used:
            raise StudyError(f"invalid study config: base: the base files form a loop at {path}")
        used.append(path)
        data = load_study_file(path)
        chain.append(data)
        base = data.get("base")
    out: dict = {}
    for layer in reversed(chain):
        out = merge(out, layer)
    out["base"] = None
    if "name" not in overlay and configfiles:
        out["name"] = Path(list(configfiles)[-1]).stem
    return out, used


def _json_path(error) -> str:
    """``contrasts[1]`` / ``run.fill_fraction`` for a jsonschema error."""
    out = ""
    for part in error.absolute_path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _defaulting_validator(schema_dict: dict):
    """A Draft 2020-12 validator that also fills each ``default`` in (as snakemake.utils.validate does)."""
    from jsonschema import Draft202012Validator, validators

    check_properties = Draft202012Validator.VALIDATORS["properties"]

    def properties(validator, props, instance, sub):
        if isinstance(instance, dict):
            for key, subschema in props.items():
                if "default" in subschema:
                    instance.setdefault(key, json.loads(json.dumps(subschema["default"])))
        yield from check_properties(validator, props, instance, sub)

    return validators.extend(Draft202012Validator, {"properties": properties})(schema_dict)


def _describe(error) -> str:
    """``key: problem`` for one schema error; unknown keys get the list of allowed ones."""
    text = f"{_json_path(error)}: {error.message}"
    if error.validator == "additionalProperties" and isinstance(error.schema.get("properties"), dict):
        text += " (allowed keys: " + ", ".join(error.schema["properties"]) + ")"
    if error.validator in ("minProperties", "maxProperties") and isinstance(error.schema.get("properties"), dict):
        lo, hi = error.schema.get("minProperties", 0), error.schema.get("maxProperties")
        count = f"exactly {lo}" if lo == hi else (f"{lo} to {hi}" if hi is not None else f"at least {lo}")
        text += f" (allowed: {count} of " + ", ".join(error.schema["properties"]) + ")"
    return text


def validate_study(config: dict, schema_path=None) -> dict:
    """Check a study dict against the JSON schema; returns a copy with the schema defaults filled in.

    Raises StudyError naming the offending key (e.g. ``contrasts[1]: 0 is less than or equal to the
    minimum of 0``). Run values are checked again, run by run, by bandsim.params.RunConfig when the
    study is expanded."""
    config = json.loads(json.dumps(config))  # deep copy, plain types
    _check_renamed(config, "the configuration")
    name = config.get("name")
    if isinstance(name, str) and not re.match(NAME_PATTERN, name):
        raise StudyError(f"invalid study config: name: {name!r} is not a folder name for results/<name>/; "
                         "allowed: letters, digits, '_' and '-', starting with a letter or digit (a study "
                         "without a name: key is named after its --configfile)")
    errors = sorted(_defaulting_validator(schema(schema_path)).iter_errors(config),
                    key=lambda e: [str(p) for p in e.absolute_path])
    if errors:
        raise StudyError("invalid study config: " + "; ".join(_describe(e) for e in errors))
    if name in RESERVED_NAMES:
        raise StudyError(f"invalid study config: name: {name!r} is reserved (results/{name}/ holds the output "
                         f"of {RESERVED_NAMES[name]}); give the study another name")
    return config

