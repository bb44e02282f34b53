"""Each case of the table written to disk and loaded once for the whole run."""

from __future__ import annotations

import pytest

from conformance.bench import Loaded, load_case
from conformance.cases import BY_NAME


@pytest.fixture(scope="package")
def bench(tmp_path_factory):
    """bench(case_name) -> the case's scene file, Scene and Database (written once)."""
    loaded: dict[str, Loaded] = {}

    def get(name: str) -> Loaded:
        if name not in loaded:
            loaded[name] = load_case(BY_NAME[name], tmp_path_factory.mktemp(name))
        return loaded[name]

    return get
