# The bingrasp reader: pure Python (h5py + numpy; PyTorch optional for bingrasp.torch).
# A setup.py without a pyproject.toml on purpose: pip then builds with the setuptools already
# installed (Debian's python3-setuptools) instead of downloading a build backend, so
# `pip install ./python` works offline.
import importlib.util

from setuptools import setup

# Debian ships h5py under the distribution name "h5py._debian_h5py_serial", which pip does not
# count as "h5py": ask for it only when it is not importable already.
requires = ["numpy"]
if importlib.util.find_spec("h5py") is None:
    requires.append("h5py")

setup(
    name="bingrasp",
    version="0.1.0",
    description="Read bingrasp bin-picking grasp datasets (HDF5) in Python and PyTorch",
    packages=["bingrasp"],
    python_requires=">=3.9",
    install_requires=requires,
    extras_require={"torch": ["torch"]},
)
