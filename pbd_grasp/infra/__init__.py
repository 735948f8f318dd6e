"""Infrastructure every part uses and none is about: the package's data files (resources), /proc (procfs),
plausible stream stamps (streams), CDR bytes of the lane's messages (cdr), the command line's argument
types (argtypes) and plug-ins by name (plugins: entry points). Plain Python; may import the vocabulary
and robot/ (argtypes checks values against robot.limits).
"""
