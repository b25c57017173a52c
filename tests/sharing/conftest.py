import pytest


@pytest.fixture
def with_sharing(monkeypatch):
    """The sharing plugin among the installed problems, whether or not its entry point is."""
    import evoforage.problems as problems
    from evoforage.problems.sharing.plugin import SharingPlugin

    found = problems.available_problems()
    if "sharing" not in found:
        found = {**found, "sharing": SharingPlugin()}
        monkeypatch.setattr(problems, "available_problems", lambda: found)
    monkeypatch.setattr(problems, "_CACHE", found)
    return found["sharing"]


@pytest.fixture(scope="module")
def sharing_site(tmp_path_factory):
    """A site directory whose dist-info registers the sharing entry point, for ``evoforage``
    run in a subprocess (the installed metadata may predate the plugin); put it on
    ``PYTHONPATH`` before the repository."""
    site = tmp_path_factory.mktemp("site")
    info = site / "evoforage_sharing_test-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: evoforage-sharing-test\n"
                                   "Version: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[evoforage.problems]\nsharing = evoforage.problems.sharing.plugin:SharingPlugin\n")
    return site
