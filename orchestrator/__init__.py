"""hexsim's FMI master: SSP system, scenarios, coupling algorithms, results, CLI and studies."""
