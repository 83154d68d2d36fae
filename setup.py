"""Build torchlight and its op library ``torchlight._C``.

Build it against the torch that is already installed:

    pip install torch==2.13.0            # or the CUDA build you want
    pip install --no-build-isolation -e .

Environment:
    FORCE_CUDA=1            compile the CUDA kernels even when no GPU is visible (needs nvcc and a CUDA torch)
    TORCHLIGHT_FORCE_CPU=1  never compile the CUDA kernels
    TORCH_CUDA_ARCH_LIST    the GPU architectures to compile for, e.g. "8.0;9.0"
"""
import glob
import os
import sys

from setuptools import find_packages, setup

_ISOLATION_HELP = (
    "torchlight must be built against the torch you have installed, and pip's build isolation hides it "
    "(or would download another, multi-GB torch). Install torch first, then build without isolation:\n"
    "    pip install torch==2.13.0\n"
    "    pip install --no-build-isolation -e .\n"
)

try:
    import torch
    from torch.utils.cpp_extension import CUDA_HOME, BuildExtension, CppExtension, CUDAExtension
except ImportError:
    sys.exit("torchlight: torch is not importable in this build environment.\n" + _ISOLATION_HELP)

if "pip-build-env" in (torch.__file__ or ""):
    sys.exit("torchlight: building inside pip's isolated build environment.\n" + _ISOLATION_HELP)


def _use_cuda() -> bool:
    if os.environ.get("TORCHLIGHT_FORCE_CPU", "0") == "1":
        return False
    cuda_torch = torch.version.cuda is not None and CUDA_HOME is not None
    if os.environ.get("FORCE_CUDA", "0") == "1":
        if not cuda_torch:
            sys.exit("torchlight: FORCE_CUDA=1 needs a CUDA build of torch and nvcc (CUDA_HOME); "
                     f"found torch {torch.__version__} (CUDA {torch.version.cuda}), CUDA_HOME={CUDA_HOME}.")
        return True
    return cuda_torch and torch.cuda.is_available()


def _extension():
    here = os.path.dirname(os.path.abspath(__file__))
    sources = sorted(glob.glob(os.path.join("csrc", "*.cpp")) + glob.glob(os.path.join("csrc", "cpu", "*.cpp")))
    # at::parallel_for runs on OpenMP in torch's CPU builds; without -fopenmp its pragma is ignored and
    # the kernels run on one thread.
    # -g0: Python's flags ask for debug information, which for torch's headers is most of the build's
    # time (docs/design.md, "Building").
    cxx_flags = ["-O3", "-g0", "-std=c++17", "-fdiagnostics-color=always", "-fopenmp"]
    link_flags = ["-fopenmp"]
    include_dirs = [os.path.join(here, "csrc")]
    if _use_cuda():
        sources += sorted(glob.glob(os.path.join("csrc", "cuda", "*.cu")))
        return CUDAExtension("torchlight._C", sources, include_dirs=include_dirs, extra_link_args=link_flags,
                             extra_compile_args={"cxx": cxx_flags, "nvcc": ["-O3", "-std=c++17"]})
    return CppExtension("torchlight._C", sources, include_dirs=include_dirs, extra_compile_args={"cxx": cxx_flags},
                        extra_link_args=link_flags)


setup(
    name="torchlight",
    version="0.1.0",
    description="Inverse lighting by voting: where to put lights so a room gets the illumination you painted",
    long_description=open("README.md", encoding="utf-8").read() if os.path.exists("README.md") else "",
    long_description_content_type="text/markdown",
    packages=find_packages(include=["torchlight", "torchlight.*"]),
    # The studio's page: its HTML and scripts, and three.js + three-mesh-bvh vendored from npm
    # (scripts/vendor_js.sh, pinned by torchlight/studio/package-lock.json).
    package_data={"torchlight.studio": ["static/*.html", "static/*.js", "static/*.css", "static/vendor/*",
                                        "static/vendor/*/*", "static/vendor/*/*/*/*", "package.json",
                                        "package-lock.json"]},
    python_requires=">=3.9",
    # torch is not listed: it must already be installed (see above), so pip never resolves a torch itself.
    # fastapi + uvicorn: the studio's small ASGI server (torchlight studio), websockets for its progress channel;
    # httpx: FastAPI's test client; playwright: the browser test (driving Debian's chromium).
    install_requires=["kornia>=0.7", "numpy>=1.23", "trimesh>=4.0", "open3d>=0.18", "tqdm>=4.60", "pillow>=9.0",
                      "fastapi>=0.110", "uvicorn>=0.27", "websockets>=12"],
    # pytest-xdist: the suite on two workers, one per core (on the 2-core CI machine 9 min instead of 16-17).
    extras_require={"test": ["pytest>=7", "pytest-xdist>=3.5", "scipy>=1.10", "pyradiance>=1.0", "httpx>=0.27",
                             "playwright>=1.40", "hypothesis>=6.100"],
                    # The docs site (mkdocs build --strict, run by tests/test_readme.py).
                    "docs": ["mkdocs>=1.6", "mkdocs-material>=9.5"]},
    ext_modules=[_extension()],
    cmdclass={"build_ext": BuildExtension},
    entry_points={"console_scripts": ["torchlight=torchlight.cli:run"]},
)
