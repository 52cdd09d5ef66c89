import pytest

from inhand.errors import ConfigError
from inhand.loop.phase import substeps_per_tick


def test_substeps_integer_multiple():
    assert substeps_per_tick(0.002, 0.01) == 5
    assert substeps_per_tick(0.001, 0.003) == 3


@pytest.mark.parametrize(("physics", "control"), [(0.002, 0.003), (0.002, 0.001), (0.0, 0.01)])
def test_substeps_rejects_non_multiples(physics, control):
    with pytest.raises(ConfigError, match=r"control_dt|> 0"):
        substeps_per_tick(physics, control)
