"""The offline-map query benchmark (paper, Table I; DESIGN.md section 4 "Query SR").

Harness side: it reads scenes and ground truth. ``config`` (the YAML), ``generate`` (the
query set and its file), ``scoring`` (the success rule, intervals), ``run`` (maps built from
the survey, queries asked, answers and the SR table written), ``figure`` (``queries.png``).
"""
