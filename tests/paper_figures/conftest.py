"""A session-wide output folder, so figures that share 3D runs share the sweep cache
(si_polydispersity reuses the runs of fig4: same jobs, same keys)."""

import pytest


@pytest.fixture(scope="session")
def shared_out(tmp_path_factory):
    return tmp_path_factory.mktemp("figures")
