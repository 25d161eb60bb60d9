"""Campaign hook: where the jet folder carries initial and final bed PSDs, ``labreduce run`` validates the
campaign kernels with the PBM (``<out>/pbm_validation/``). Runs after the kernels hook (module-name order)."""
from labreduce.kinds.jet.validation import campaign_hook
from labreduce.campaign.run import register_campaign_hook

register_campaign_hook(campaign_hook)
