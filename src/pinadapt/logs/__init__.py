"""Logs a robot writes: the file formats pinadapt reads (``pinadapt identify --log``) and
writes (:mod:`.format`), and a log streamed as a control loop runs (:mod:`.recorder`).
"""

from .format import MAX_LOG_ROWS, LogWarning, RobotLog, read_log, write_log
from .recorder import LogWriter

__all__ = ["MAX_LOG_ROWS", "LogWarning", "LogWriter", "RobotLog", "read_log", "write_log"]
