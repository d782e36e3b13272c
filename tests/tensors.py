"""torch.testing.assert_close's check for the CPU tensors of the tests, without its first-use
import of torch.distributed.tensor (~2 s): same shape, dtype and values within torch's
default tolerances for the dtype (or those given); NaN is never close.
"""

import numpy as np
import torch

# torch.testing.assert_close's defaults: dtype -> (rtol, atol)
DEFAULT_TOLERANCES = {
    torch.float16: (1e-3, 1e-5),
    torch.bfloat16: (1.6e-2, 1e-5),
    torch.float32: (1.3e-6, 1e-5),
    torch.float64: (1e-7, 1e-7),
}


def assert_close(actual, expected, *, rtol=None, atol=None) -> None:
    assert isinstance(actual, torch.Tensor) and isinstance(expected, torch.Tensor)
    assert actual.shape == expected.shape, f"shapes {actual.shape} != {expected.shape}"
    assert actual.dtype == expected.dtype, f"dtypes {actual.dtype} != {expected.dtype}"
    if rtol is None and atol is None:
        rtol, atol = DEFAULT_TOLERANCES.get(actual.dtype, (0.0, 0.0))
    elif rtol is None or atol is None:
        raise ValueError("give both rtol and atol, or neither")
    np.testing.assert_allclose(
        actual.detach().numpy(), expected.detach().numpy(), rtol=rtol, atol=atol, equal_nan=False
    )
