"""mb_rig_common.arrays: numpy arrays into message float64[] fields, element for element."""
import array

import numpy as np

from mb_rig_common.arrays import float64_array


def test_float64_array_holds_the_samples_in_c_order_whatever_the_layout_and_dtype():
    x = np.arange(12, dtype=np.float64).reshape(3, 4) * 0.1
    for values, expected in ((x, x.ravel()), (x.T, x.T.ravel()), (x[:, ::2], x[:, ::2].ravel()),
                             (x.astype(np.float32), x.astype(np.float32).astype(np.float64).ravel())):
        out = float64_array(values)
        assert isinstance(out, array.array) and out.typecode == 'd'
        assert list(out) == [float(v) for v in expected]  # bit for bit: the conversion is a copy
    assert len(float64_array(np.zeros((2, 0)))) == 0
