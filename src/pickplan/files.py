"""What every pickplan input file shares: names, YAML/JSON parsing, one-line validation errors;
and writing output all or nothing."""

from __future__ import annotations

import json
import os
import secrets
from pathlib import Path
from typing import Annotated

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from pickplan.errors import InputError

# Names become PDDL object names; UP's reader lowercases everything, so only
# lowercase identifiers survive a round trip unchanged.
Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$", max_length=40)]


class Strict(BaseModel):
    """Input files: unknown fields are errors, values are frozen, NaN and infinity are refused."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def parse_mapping(path: Path, text: str) -> dict:
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(text)
        else:
            data = yaml.safe_load(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}:{exc.lineno}: malformed JSON: {exc.msg}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark else str(path)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{where}: malformed YAML: {problem}") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a mapping of fields, got {type(data).__name__}")
    return data


def first_error(exc: ValidationError) -> str:
    """The first error as `field: what is wrong`, the field as the file writes it (pieces[0].pick_mm)."""
    err = exc.errors()[0]
    field = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in err["loc"]).lstrip(".")
    msg, ctx = err["msg"], err.get("ctx", {})
    if err["type"] == "extra_forbidden":
        msg = "unknown field"
    elif err["type"] == "missing":
        msg = "missing field"
    elif err["type"] == "union_tag_invalid":
        field = f"{field}.{ctx['discriminator'].strip(chr(39))}"
        msg = f"'{ctx['tag']}' is none of {ctx['expected_tags']}"
    elif err["type"] in ("too_long", "too_short") and "actual_length" in ctx:
        least, most = ctx.get("min_length"), ctx.get("max_length")
        wanted = f"at most {most}" if err["type"] == "too_long" else f"at least {least}"
        msg = f"{wanted} {'value' if (most or least) == 1 else 'values'}, got {ctx['actual_length']}"
    msg = msg.removeprefix("Value error, ")
    return f"{field}: {msg}" if field else msg


def write_files(outdir: str | Path, files: dict[str, str | bytes]) -> list[Path]:
    """Write every file or none of them. Each is staged in outdir under a fresh name, created
    exclusively (so a link planted there is never followed), then renamed onto its name: a rename
    replaces a link there instead of writing through it, and never leaves a half-written file."""
    outdir = Path(outdir)
    staged: list[tuple[Path, Path]] = []
    try:
        outdir.mkdir(parents=True, exist_ok=True)
        for name in files:
            if (outdir / name).is_dir() and not (outdir / name).is_symlink():
                raise InputError(f"{outdir / name}: is a folder; cannot write {name} there")
        for name, content in files.items():
            tmp = outdir / f".{name}.{secrets.token_hex(8)}.tmp"
            handle = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # O_EXCL: never through a link
            staged.append((tmp, outdir / name))
            with open(handle, "wb") as f:
                f.write(content.encode() if isinstance(content, str) else content)
        for tmp, final in staged:
            os.replace(tmp, final)
    except OSError as exc:
        raise InputError(f"{outdir}: cannot write output ({exc.strerror or exc})") from None
    finally:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
    return [final for _, final in staged]
