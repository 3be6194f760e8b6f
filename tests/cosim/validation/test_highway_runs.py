"""The validation sweep covers every published configuration once per seed."""

from __future__ import annotations

from pathlib import Path

import pytest

from cosim.validation.highway_runs import planned
from cosim.validation.sepulcre import HEADER_BYTES, load_reference

ROOT = Path(__file__).resolve().parents[3]
SWEEP = ROOT / "scenarios" / "highway_validation.toml"
REFERENCE = ROOT.parent / "shared/reference/data/sepulcre2022_pdr_vs_distance.csv"


@pytest.mark.skipif(not REFERENCE.exists(), reason="shared/ reference data not beside the clone")
def test_every_published_configuration_runs_once_per_seed() -> None:
    runs = planned(SWEEP, ("sweep.seeds=1",))
    names = {str(rel.parent) for rel, _ in runs}
    assert names == {c.name for c in load_reference(REFERENCE)}
    assert len(runs) == len(names)  # the grid point equal to a reference runs once
    for rel, sc in runs:
        assert sc.traffic.header_bytes == HEADER_BYTES
        assert sc.outputs.frames == "none"
        assert sc.channel.params["reception"]["error_model"] == "goubet2015"
        assert rel.name == "seed1"


def test_only_selects_configurations() -> None:
    only = ("0.06vehm_6Mbps_10Hz_Pt15_190Bytes",)
    runs = planned(SWEEP, ("sweep.seeds=1",), only)
    assert [str(rel) for rel, _ in runs] == [f"{only[0]}/seed1"]
    assert runs[0][1].radio.tx_power_dbm == 15.0
