"""Pure environment models: wind, gusts, turbulence, additive disturbances, scenarios (no I/O).

Public API (docs/scenarios.md):

    load_scenario(name_or_path="calm", seed=None) -> Scenario
    list_scenarios() -> list[str]
    Scenario.sample(t_s, dt_s, state) -> ExternalInput     # once per integration chunk
    Scenario.reset(seed=None); Scenario.apply_mismatch(airframe) -> airframe
    Scenario.name / description / airframe / base_altitude_m / mismatch / faults / seed

Only ``loader`` reads files; the models themselves are pure.
"""
from sitl_plant.environment.loader import (DEFAULT_SCENARIO, ScenarioError, list_scenarios,
                                           load_scenario)
from sitl_plant.environment.scenario import Fault, Mismatch, Scenario

__all__ = ["DEFAULT_SCENARIO", "Fault", "Mismatch", "Scenario", "ScenarioError",
           "list_scenarios", "load_scenario"]
