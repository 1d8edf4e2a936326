"""Campaign runs use the compiled loop and record it in each row's extra metrics."""

import json

from auvtrack._jit import jit_mode
from auvtrack.campaigns.executors import SerialExecutor
from auvtrack.campaigns.runner import read_results, run_campaign
from auvtrack.campaigns.spec import load_campaign


def test_campaign_rows_record_the_compiled_engine(tiny_campaign, tmp_path):
    spec = load_campaign(tiny_campaign(runs=1))
    res = run_campaign(spec, tmp_path / "out", SerialExecutor(), figures=False)
    assert res.complete
    df = read_results(tmp_path / "out")
    want = "compiled" if jit_mode().startswith("numba") else "python"
    assert [json.loads(e)["engine"] for e in df["extra_metrics"]] == [want, want]
