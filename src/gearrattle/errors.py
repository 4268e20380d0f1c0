"""The one error type user input can raise; the CLI turns it into one line and exit 2."""


class GearRattleError(ValueError):
    """Invalid or out-of-range input, with a message that names the parameter and its range."""


class RegimeWarning(UserWarning):
    """Parameters outside the asymptotic regime of the paper (δ ~ β ~ ε small, ε < 4πδ)."""
