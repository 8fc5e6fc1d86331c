"""The paper's study: which runs make Table I and the ablations (:mod:`~ctjax.study.plan`),
running them as processes (:mod:`~ctjax.study.runner`), and the report's tables
(:mod:`~ctjax.study.report`) and figures (:mod:`~ctjax.study.figures`), built from the runs'
logs alone. ``python -m ctjax.reproduce`` is its command line."""
