"""Shared test fixtures and the suite's two rules: which skips are allowed, and what counts as slow.

Skips. A test may skip only for what a user can legitimately lack: the third-party assets beside
the clone (``../shared/assets``), npm / the glTF validator, Chromium, Blender's ``bpy`` (its own
venv, which needs Python 3.11 and the network at setup), Playwright (the dev extra's browser driver, missing from a
venv set up before it joined the extra), or the optional ``detect`` extra. Any other skip (the project's own module, the shipped generic head, the sample rig or a
pipeline file missing or failing to load) is a failure: it would hide a broken checkout.

Slow. A test whose setup + call + teardown uses more than ``SLOW_CPU_S`` seconds of CPU (this
process and its finished subprocesses) must carry ``@pytest.mark.slow``, so that
``pytest -m "not slow"`` is an honest inner loop. CPU time, not wall time, so a loaded machine
does not make a test "slow"; the suite fails when an unmarked test uses more than twice the
threshold, and lists the ones between one and two thresholds as a warning. A fixture shared by
several tests (module or session scope) is counted on its own, not on the test that happens to
set it up first, with four times the allowance, since its cost is paid once.

Layout. Every test folder is a package (``__init__.py``), so pytest imports the modules as
``tests.<package>.test_<topic>`` with the repository root on ``sys.path``: test files with the
same name in two folders do not clash, and helpers are imported as ``tests.support.<module>``.
"""

from __future__ import annotations

import resource
from pathlib import Path

import pytest

from tests.support.paths import ASSETS

ALLOWED_SKIPS = (
    "third-party asset",  # ../shared/assets is not beside this clone
    "node is not installed",
    "gltf-validator is not installed",
    "no Chromium installed",
    "bpy is not installed",
    "the 'detect' extra is not installed",
)
"""Prefixes of the skip reasons a test may give (see the module docstring)."""

SLOW_CPU_S = 5.0
"""CPU seconds above which a test must be marked ``slow`` (2x this fails the suite)."""


@pytest.fixture
def assets() -> Path:
    if not ASSETS.is_dir():
        pytest.skip(f"third-party assets folder {ASSETS} is absent")
    return ASSETS


def pytest_collection_modifyitems(config, items):
    """Slow tests first, the collection order kept otherwise: with several workers (``make test``
    runs pytest-xdist) the longest tests start early instead of ending the run alone."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


def _skip_reason(longrepr) -> str:
    """The message of a skip report (pytest stores it as (file, line, 'Skipped: msg'))."""
    msg = longrepr[2] if isinstance(longrepr, tuple) and len(longrepr) == 3 else str(longrepr)
    return msg.removeprefix("Skipped: ")


def _allowed(reason: str) -> bool:
    return reason.startswith(ALLOWED_SKIPS) or reason.startswith("third-party assets folder")


def _fail_disallowed_skip(report) -> None:
    if report.skipped and not hasattr(report, "wasxfail"):
        reason = _skip_reason(report.longrepr)
        if not _allowed(reason):
            report.outcome = "failed"
            report.longrepr = f"a skip that hides a failure (not an allowed reason, see tests/conftest.py): {reason}"


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    _fail_disallowed_skip(outcome.get_result())


def _cpu_s() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


_CPU: dict[str, float] = {}
"""CPU seconds of each unmarked test, without the setup of fixtures shared by several tests."""
_SHARED: dict[str, float] = {}
"""CPU seconds of each shared (module/session/class scope) fixture's setup requested by an unmarked test."""
_shared_now = [0.0]
"""CPU seconds spent so far in this process setting up shared fixtures."""


@pytest.hookimpl(hookwrapper=True)
def pytest_fixture_setup(fixturedef, request):
    t0 = _cpu_s()
    yield
    if fixturedef.scope != "function":
        dt = _cpu_s() - t0
        _shared_now[0] += dt
        item = getattr(request, "_pyfuncitem", None)  # the test whose setup triggered the fixture
        if item is not None:
            item.user_properties.append(("shared_fixture", [f"{fixturedef.baseid or '<conftest>'}::{fixturedef.argname}", dt]))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    item._cpu_start = (_cpu_s(), _shared_now[0])
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Fail disallowed skips; on the teardown report, the test's CPU seconds (setup + call +
    teardown, shared fixtures apart) travel as a user property, so that the process that prints
    the summary gets them also when the tests ran in pytest-xdist workers."""
    outcome = yield
    report = outcome.get_result()
    _fail_disallowed_skip(report)
    if call.when == "teardown" and item.get_closest_marker("slow") is None and hasattr(item, "_cpu_start"):
        cpu0, shared0 = item._cpu_start
        report.user_properties.append(("cpu_s", _cpu_s() - cpu0 - (_shared_now[0] - shared0)))


def pytest_runtest_logreport(report):
    """Collect the CPU figures of unmarked tests (those whose teardown report carries ``cpu_s``)."""
    if report.when != "teardown" or not any(k == "cpu_s" for k, _ in report.user_properties):
        return
    for key, value in report.user_properties:
        if key == "cpu_s":
            _CPU[report.nodeid] = value
        elif key == "shared_fixture":
            name, dt = value
            _SHARED[name] = _SHARED.get(name, 0.0) + dt


def _unmarked_slow(factor: float) -> list[tuple[str, float]]:
    """Unmarked tests and the shared fixtures they request, over ``factor`` thresholds (shared
    fixtures get four: their cost is paid once for several tests)."""
    rows = [(k, v) for k, v in _CPU.items() if v > factor * SLOW_CPU_S]
    rows += [(f"{k} (shared fixture)", v) for k, v in _SHARED.items() if v > 4 * factor * SLOW_CPU_S]
    return sorted(rows, key=lambda kv: -kv[1])


def pytest_terminal_summary(terminalreporter):
    warn = [kv for kv in _unmarked_slow(1.0) if kv[1] <= 2 * SLOW_CPU_S]
    bad = _unmarked_slow(2.0)
    if warn:
        terminalreporter.section(f"unmarked tests near the slow threshold ({SLOW_CPU_S:g}-{2 * SLOW_CPU_S:g} s CPU)")
        for nodeid, cpu in warn:
            terminalreporter.line(f"{cpu:7.1f} s CPU  {nodeid}")
    if bad:
        terminalreporter.section(f"FAILED: unmarked slow tests (over {2 * SLOW_CPU_S:g} s CPU): mark them @pytest.mark.slow")
        for nodeid, cpu in bad:
            terminalreporter.line(f"{cpu:7.1f} s CPU  {nodeid}")


def pytest_sessionfinish(session, exitstatus):
    if hasattr(session.config, "workerinput"):  # a pytest-xdist worker: the controller decides
        return
    if _unmarked_slow(2.0) and session.exitstatus == 0:
        session.exitstatus = 1


@pytest.fixture(scope="session")
def generic_model():
    """The shipped generic head (:func:`workbench.generic.model.load_model` of the default card), loaded once.

    Shared by every test that reads it: tests must not modify its arrays in place.
    """
    from workbench.generic.model import default_card_path, load_model

    return load_model(default_card_path())
