"""Evaluation: what a flight is judged on.

``metrics`` (the document's mission success indicators of one trajectory), ``endurance``
(a mission measured in days: the first failure and the days one by one) and ``truths``
(a plan flown in winds it did not see: distributions, median / p10 / worst, the operator's
rule beside it).
"""
