"""The command layer: what the ``dronerace`` subcommands run (parse -> run -> print / plot).

It sits above every library layer (``sim -> world -> sensors -> env -> learn -> evaluate -> app``)
and is imported by nothing below it; :mod:`dronerace.cli` parses the arguments and calls it.
:mod:`dronerace.app.plots` is the one module that draws figures.
"""
