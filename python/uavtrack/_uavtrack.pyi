# Type stubs of the native module `uavtrack._uavtrack` (checked against the
# built module by `mypy.stubtest` in the tests). The documented public API
# is in `uavtrack/_api.py`; this module is private.
from typing import Any, Dict, List, Optional, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
SENSOR_KEYS: List[str]
__all__ = [
    "NativeScenario",
    "plan",
    "evaluate",
    "simulate",
    "montecarlo_runs",
    "montecarlo_study",
    "check_options",
    "run_seed",
    "_panic_for_test",
    "__version__",
    "SENSOR_KEYS",
]

@final
class NativeScenario:
    @staticmethod
    def from_toml(text: str) -> NativeScenario: ...
    @staticmethod
    def from_table_json(text: str) -> NativeScenario: ...
    def table_json(self) -> str: ...
    @staticmethod
    def load(path: str) -> NativeScenario: ...
    @staticmethod
    def preset_text(name: str) -> str: ...
    @staticmethod
    def preset_names() -> List[str]: ...
    def to_toml(self) -> str: ...
    def with_horizon(self, horizon: int) -> NativeScenario: ...
    def with_state(
        self,
        uav_states: Optional[npt.NDArray[np.float64]] = None,
        target_means: Optional[npt.NDArray[np.float64]] = None,
        target_covs: Optional[npt.NDArray[np.float64]] = None,
    ) -> NativeScenario: ...
    def state(
        self,
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def facts(self) -> Dict[str, Any]: ...
    @property
    def name(self) -> str: ...
    @property
    def horizon(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def n_uavs(self) -> int: ...
    @property
    def n_targets(self) -> int: ...
    def __eq__(self, value: object, /) -> bool: ...

def plan(
    scenario: NativeScenario,
    options: Dict[str, Any],
    initial: Optional[npt.NDArray[np.float64]] = None,
) -> Dict[str, Any]: ...
def evaluate(
    scenario: NativeScenario, controls: npt.NDArray[np.float64]
) -> Dict[str, Any]: ...
def simulate(
    scenario: NativeScenario,
    options: Dict[str, Any],
    steps: int,
    run: int,
    warm_start: bool,
    blind: Union[bool, str, None] = None,
) -> Dict[str, Any]: ...
def montecarlo_runs(
    scenario: NativeScenario,
    options: Dict[str, Any],
    steps: int,
    warm_start: bool,
    runs: List[int],
    blind: Union[bool, str, None] = None,
    per_step: bool = False,
) -> Tuple[str, Dict[str, Any], Optional[Dict[str, Any]]]: ...
def montecarlo_study(
    scenario: NativeScenario,
    options_list: List[Dict[str, Any]],
    steps: int,
    warm_start: bool,
    runs: int,
    out: str,
    resume: bool,
    blind: Union[bool, str, None] = None,
) -> Tuple[List[str], List[Dict[str, Any]], int, List[str]]: ...
def check_options(options: Dict[str, Any]) -> str: ...
def run_seed(master: int, run: int) -> int: ...
def _panic_for_test() -> None: ...
