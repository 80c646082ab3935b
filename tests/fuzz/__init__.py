"""A property-based fuzzer of every input the project reads (benchmarks/robustness.py runs it at
scale, tests/test_robustness.py a fast slice).

* :mod:`fuzz.formats`: hypothesis strategies of cases, one per file format or interface;
* :mod:`fuzz.yamltext`: raw YAML text with what ``yaml.safe_dump`` never writes;
* :mod:`fuzz.harness`: the sandbox, the worker process and the oracle (:func:`~fuzz.harness.judge`);
* :mod:`fuzz.entries`: the project's entry points as the worker calls them;
* :mod:`fuzz.rules`: the documented rules an accepted input or a written output must keep;
* :mod:`fuzz.campaign`: one campaign of one format; :mod:`fuzz.issue36`: the issue's 20 defect
  classes, to measure the oracle on the code before their fixes.
"""
