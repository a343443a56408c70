"""Examples are run so that they never rot."""
import importlib.util
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_run_composers_example_writes_videos(tmp_path):
    mod = load("run_composers")
    results = mod.main(["--task", "ButtonUnmaskSwap", "--episode", "0", "--out", str(tmp_path)])
    assert results["oracle"] == "success"
    assert results["current_view"] in ("success", "fail", "timeout")
    videos = sorted(tmp_path.glob("*.mp4"))
    assert len(videos) == 2 and all(v.stat().st_size > 10_000 for v in videos)
