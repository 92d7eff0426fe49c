# Copyright 2026 pr-singularity-monitor maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Limb pairs of the Omega_ij indices (paper secs. 2.3, 3.2).

The Output Twist Screws themselves are computed in closed_form.py: with every actuator but i
locked, eq. (6) (zero reciprocal product with the locked actuators' TWS, eq. (17)) together with
v_y = 0 and eq. (20) says that the platform velocity X_dot_i spans the null space of dq/dX with
row i removed. Column i of adj(dq/dX) spans that null space (A adj(A) = det(A) I) and stays
defined at a singularity, so no nonlinear solve is needed. The OTS is the twist (w; v_Om) of
X_dot_i at O_m, normalised so |w| = 1 (eq. 18).
"""

from __future__ import annotations

PAIRS: tuple[tuple[int, int], ...] = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
"""Limb pairs (0-based) in the order (1,2), (1,3), (1,4), (2,3), (2,4), (3,4)."""

PAIR_LABELS: tuple[str, ...] = tuple(f'{i + 1}{j + 1}' for i, j in PAIRS)
