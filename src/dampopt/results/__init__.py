"""Presenting what a study computed: post-processing an outcome into the typed
``Result`` (road metrics, sizing), the result.json arrangement and the printed
summary, the plots, and the results folders written atomically and never over
anything dampopt did not write, including the job that runs a study into one.
(Not the repository's ``results/`` folder of committed outputs.)"""
