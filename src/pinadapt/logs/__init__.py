"""Logs a robot writes: the file formats pinadapt reads (``pinadapt identify --log``) and
writes (:mod:`.format`).
"""

from .format import MAX_LOG_ROWS, LogWarning, RobotLog, read_log, write_log

__all__ = ["MAX_LOG_ROWS", "LogWarning", "RobotLog", "read_log", "write_log"]
