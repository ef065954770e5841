"""rodsim.metrics stands alone (issue 17): it computes from a history's columns and does not import
rodsim.result, not even lazily inside a function, so the two modules do not import each other."""
import ast
from pathlib import Path

import rodsim.metrics


def test_metrics_does_not_import_result():
    tree = ast.parse(Path(rodsim.metrics.__file__).read_text(encoding="utf-8"))
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    imported |= {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
    assert not {"result", "rodsim.result"} & imported, imported
