"""What every pickplan input file shares: names, reading, YAML/JSON parsing, one-line validation
errors; and writing output all or nothing."""

from __future__ import annotations

import json
import os
import re
import reprlib
import secrets
import stat
import sys
from collections.abc import Hashable
from pathlib import Path
from typing import Annotated, BinaryIO, TypeVar

import yaml
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from pickplan.errors import InputError

# Names become PDDL object names; UP's reader lowercases everything, so only
# lowercase identifiers survive a round trip unchanged.
Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$", max_length=40)]
# Files are read strictly (load_model), but YAML and JSON have no tuple or path: a file writes a
# list for a tuple (its items keep their exact types) and a string for a path.
FromList = BeforeValidator(lambda value: tuple(value) if isinstance(value, list) else value)
FromString = BeforeValidator(lambda value: Path(value) if isinstance(value, str) else value)

# Caps on what a loader reads, far above any real file, so that a wrong path (a disk image, a device,
# a file that keeps growing) fails at once instead of filling memory:
# - scenes and cells take kilobytes; a part on each of 200 x 200 waypoints would take 3 MB;
# - plan.json takes about 600 bytes per arm and step: 10 arms x 40,000 steps fit;
# - db_collision.csv, the largest database file (CSV or .npz), takes 36 bytes per waypoint pair:
#   5,000 waypoints fit.
MAX_SCENE_BYTES = 16 << 20
MAX_PLAN_BYTES = 256 << 20
MAX_DATABASE_BYTES = 1 << 30

Model = TypeVar("Model", bound=BaseModel)


class Strict(BaseModel):
    """Input files: unknown fields are errors, values are frozen, NaN and infinity are refused."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def open_input(path: Path, what: str, limit: int) -> BinaryIO:
    """An input file (what: "scene file", ...) opened for reading: a regular file of at most limit
    bytes. Anything else (a FIFO, a device, a folder) is refused before it is opened, so it cannot block."""
    try:
        _check_regular(path, os.stat(path), what, limit)
        # non-blocking: a FIFO put in the file's place since the stat does not wait for a writer either
        f = open(os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)), "rb")
    except OSError as exc:
        raise InputError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    try:
        _check_regular(path, os.fstat(f.fileno()), what, limit)
    except InputError:
        f.close()
        raise
    return f


def _check_regular(path: Path, info: os.stat_result, what: str, limit: int) -> None:
    if not stat.S_ISREG(info.st_mode):
        raise InputError(f"{path}: not a regular file (a {what} must be one)")
    if info.st_size > limit:
        raise _too_large(path, what, limit)


def _too_large(path: Path, what: str, limit: int) -> InputError:
    return InputError(f"{path}: larger than a {what} can be (at most {limit:,} bytes)")


def read_bytes(path: Path, what: str, limit: int) -> bytes:
    """The bytes of an input file (open_input)."""
    with open_input(path, what, limit) as f:
        try:
            data = f.read(limit + 1)  # a file that grows meanwhile still stops at the cap
        except OSError as exc:
            raise InputError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    if len(data) > limit:
        raise _too_large(path, what, limit)
    return data


def read_text(path: Path, what: str, limit: int) -> str:
    """The text of an input file (open_input), UTF-8."""
    data = read_bytes(path, what, limit)
    try:
        return data.decode()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a UTF-8 text file") from None


def load_model(path: Path, model: type[Model], what: str, limit: int) -> Model:
    """Read, parse and validate one input file; a one-line error names the file and the line or field.
    Strictly: a value must have its field's type (no true or "2" for an int; a float field takes an
    int), and a field goes by the file's name for it only (schema, not schema_)."""
    data = parse_mapping(path, read_text(path, what, limit))
    try:
        return model.model_validate(data, strict=True, by_alias=True, by_name=False)
    except ValidationError as exc:
        raise InputError(f"{path}: {first_error(exc)}") from None


class _DuplicateKey(Exception):
    """A key given twice in one mapping: args (key, line, first line), or none until the line is found."""


class _UniqueKeyLoader(yaml.SafeLoader):
    """Safe YAML, but a key given twice in one mapping is an error (PyYAML keeps the last one)."""

    def construct_mapping(self, node, deep=False):
        first_line: dict = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue  # `<<: *base` merges, and keys after it override: not a duplicate
            key = self.construct_object(key_node, deep=True)
            if isinstance(key, Hashable):  # (an unhashable key: the base class says so)
                if key in first_line:
                    raise _DuplicateKey(key, key_node.start_mark.line + 1, first_line[key])
                first_line[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep)


# YAML 1.2 reads 1e-3 as a number, PyYAML (YAML 1.1) only with a dot (1.0e-3): without this resolver
# a strict float field would refuse 1e-3 as a string.
_UniqueKeyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?[0-9][0-9_]*(\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789")
)


def _unique_pairs(pairs: list[tuple]) -> dict:
    mapping = dict(pairs)
    if len(mapping) < len(pairs):
        raise _DuplicateKey  # its line: _duplicate_json_key
    return mapping


# A JSON string, a key (a string and a colon), or a brace opening or closing an object.
_JSON_TOKEN = re.compile(r'("(?:[^"\\]|\\.)*")(\s*:)?|[{}]')


def _duplicate_json_key(text: str) -> tuple[str, int, int]:
    """The first key given twice in one object of a JSON text, its line and the line of its first use."""
    objects: list[dict[str, int]] = []
    line, pos = 1, 0
    for m in _JSON_TOKEN.finditer(text):
        line, pos = line + text.count("\n", pos, m.start()), m.start()
        if m.group() == "{":
            objects.append({})
        elif m.group() == "}":
            objects.pop()
        elif m.group(2):
            key = json.loads(m.group(1))
            if key in objects[-1]:
                return key, line, objects[-1][key]
            objects[-1][key] = line
    raise AssertionError("json.loads saw a duplicate key that the scan does not find")


def parse_mapping(path: Path, text: str) -> dict:
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(text, object_pairs_hook=_unique_pairs)
        else:
            data = yaml.load(text, Loader=_UniqueKeyLoader)
    except _DuplicateKey as exc:
        key, line, first = exc.args or _duplicate_json_key(text)
        raise InputError(f"{path}:{line}: duplicate key {key!r} (first on line {first})") from None
    except RecursionError:  # both parsers recurse once per level of nesting
        raise InputError(f"{path}: nested too deeply") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}:{exc.lineno}: malformed JSON: {exc.msg}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path}:{mark.line + 1}" if mark else str(path)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{where}: malformed YAML: {problem}") from None
    except ValueError:  # an integer of more digits than Python converts
        raise InputError(f"{path}: a number of more than {sys.get_int_max_str_digits()} digits") from None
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
    elif err["type"].endswith("_type") and isinstance(err["input"], (str, int, float)):
        msg = f"{msg}, not {reprlib.repr(err['input'])}"  # true or "2" where a number belongs
    msg = msg.removeprefix("Value error, ")
    return f"{field}: {msg}" if field else msg


def write_files(outdir: str | Path, files: dict[str, str | bytes]) -> list[Path]:
    """Write every file or none of them. Each is staged in outdir under a fresh name, created
    exclusively (so a link planted there is never followed), then renamed onto its name: a rename
    replaces a link there instead of writing through it, and never leaves a half-written file. A name
    may lead through subfolders (one controller's programs): they are made as needed, never through a link."""
    outdir = Path(outdir)
    staged: list[tuple[Path, Path]] = []
    try:
        outdir.mkdir(parents=True, exist_ok=True)
        for name in files:
            if (outdir / name).is_dir() and not (outdir / name).is_symlink():
                raise InputError(f"{outdir / name}: is a folder; cannot write {name} there")
            for folder in reversed((outdir / name).relative_to(outdir).parents[:-1]):
                if (outdir / folder).is_symlink():  # a subfolder's link would be followed
                    raise InputError(f"{outdir / folder}: is a link; cannot write {name} there")
                (outdir / folder).mkdir(exist_ok=True)
        for name, content in files.items():
            final = outdir / name
            tmp = final.parent / f".{final.name}.{secrets.token_hex(8)}.tmp"
            handle = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # O_EXCL: never through a link
            staged.append((tmp, final))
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
