"""One layout for the series (tisolar.io.series): a run's wide table and a study's long one become
the same instance × frame Dataset, with units; the long table is its view back."""
import numpy as np
import pandas as pd
import pytest

pytest.importorskip("xarray")

from tisolar.io.series import as_dataset, long_table  # noqa: E402


def _wide():
    rows = []
    for i, n in ((0, 4), (1, 3)):                    # instance 1 failed after 3 frames
        for k in range(n):
            rows.append(dict(instance=i, t=0.05 * k + 1e-4 * i, body_theta=0.1 * k + i, contact_force=10.0 * k))
    return pd.DataFrame(rows)


def test_wide_and_long_give_the_same_dataset_and_back():
    wide = _wide()
    ds = as_dataset(wide)
    assert dict(ds.sizes) == {"instance": 2, "frame": 4}
    assert ds["body_theta"].attrs["unit"] == "rad" and ds["contact_force"].attrs["unit"] == "N"
    np.testing.assert_allclose(ds["body_theta"].sel(instance=1).to_numpy()[:3], [1.0, 1.1, 1.2])
    assert np.isnan(ds["body_theta"].sel(instance=1, frame=3))          # not recorded
    assert ds["t"].sel(instance=1, frame=2) == pytest.approx(0.1001)
    long = wide.melt(id_vars=["instance", "t"], var_name="variable", value_name="value")
    ds2 = as_dataset(long)
    for v in ("body_theta", "contact_force"):
        np.testing.assert_array_equal(ds2[v].to_numpy(), ds[v].to_numpy())
    back = long_table(ds).sort_values(["variable", "instance", "t"]).reset_index(drop=True)
    want = long.sort_values(["variable", "instance", "t"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(back[want.columns], want, check_dtype=False)
