"""Control: reference model, nominal model and inversion, the adaptive LSSVM element and
its laws, and the controllers (DI + PD + LSSVM, and a PID baseline)."""

from auvtrack.control.adaptive import AdaptationContext, LSSVMElement, PaperLaw
from auvtrack.control.controllers import (
    ChannelDesign,
    DIController,
    PIDController,
    PIDGains,
    adapt_channel,
    channel_pseudo_control,
)
from auvtrack.control.nominal import ModelErrors, NominalModel
from auvtrack.control.reference_model import (
    ChannelGains,
    ReferenceModel,
    lyapunov_p,
    lyapunov_p_closed_form,
)

__all__ = [
    "AdaptationContext", "ChannelDesign", "ChannelGains", "DIController", "LSSVMElement",
    "ModelErrors", "NominalModel", "PIDController", "PIDGains", "PaperLaw", "ReferenceModel",
    "adapt_channel", "channel_pseudo_control", "lyapunov_p", "lyapunov_p_closed_form",
]
