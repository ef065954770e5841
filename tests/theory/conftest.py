"""Make `import rodsim` work before the package's top-level __init__ exists (no-op afterwards)."""
import importlib.util
import pathlib
import sys

if importlib.util.find_spec("rodsim") is None:
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))
