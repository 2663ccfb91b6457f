"""Does choosing the states beat asking as many random ones, on your task? One call answers.

Random, SHIV and novelty (a one-class SVM) at two budgets on three seeds of the point-reaching
task: prints the table (minus random, paired by seed, with 95 % intervals) and writes the
runs, the table, the figure's CSVs and its PNG to compare_point_reach/ (docs/library.md).
"""

from point_reach import PointReachEnv  # examples/point_reach.py; the class is the factory
from sklearn.kernel_ridge import KernelRidge

import shiv

selectors = {"shiv": shiv.SHIV(sigma=3.0, sigma_r=1.0), "novelty": shiv.NoveltyOCSVM(sigma=3.0)}
policy = KernelRidge(kernel="rbf")
result = shiv.compare(
    PointReachEnv, policy, selectors, budgets=(0.1, 0.3), seeds=range(3), iterations=4, horizon=30
)
print(result)
result.to_csv("compare_point_reach")
