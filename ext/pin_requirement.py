"""The wheel's requirement on pin: the exact version it is built against, which the
extension needs at run time (a scikit-build-core metadata provider, ext/pyproject.toml).
"""

from importlib.metadata import version


def dynamic_metadata(field, settings=None, project=None):
    """``dependencies``: ["pin==<the pin of this build>"]."""
    if field != "dependencies":
        raise ValueError(f"pin_requirement provides the dependencies, not {field!r}")
    return [f"pin=={version('pin')}"]
