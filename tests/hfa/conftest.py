import pytest


@pytest.fixture
def with_hfa(monkeypatch):
    """The hfa plugin among the installed problems, whether or not its entry point is."""
    import evoforage.problems as problems
    from evoforage.problems.hfa.plugin import HfaPlugin

    found = problems.available_problems()
    if "hfa" not in found:
        found = {**found, "hfa": HfaPlugin()}
        monkeypatch.setattr(problems, "available_problems", lambda: found)
    monkeypatch.setattr(problems, "_CACHE", found)
    return found["hfa"]
