"""The public API is small and lazy: importing tisolar does not start Taichi."""
import subprocess
import sys


def test_import_is_light():
    code = ("import sys, tisolar; assert 'taichi' not in sys.modules; "
            "from tisolar import simulate, run_ensemble, EnsembleStudy, preset; "
            "assert 'taichi' not in sys.modules; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "ok"


def test_package_works_without_distributed():
    # block the optional dependency: local studies run, the dask scheduler says what to install
    code = ("import sys; sys.modules['distributed'] = None\n"
            "import pandas as pd\n"
            "from tisolar import run_ensemble, EnsembleStudy\n"
            "st = EnsembleStudy(params=pd.DataFrame({'preload_angle': [2.0]}), base='IJ-M', t_end=0.05)\n"
            "assert len(run_ensemble(st, progress=False).summary) == 1\n"
            "try:\n"
            "    run_ensemble(st, scheduler='dask', progress=False)\n"
            "except ImportError as e:\n"
            "    assert \"pip install 'tisolar[dask]'\" in str(e); print('ok')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("ok")
