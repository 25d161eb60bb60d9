"""Campaign hook: where the jet folder carries initial and final bed PSDs, ``labreduce run`` validates the
campaign kernels with the PBM (``<out>/pbm_validation/``). Runs after the kernels hook (default hook order 50; kernels 20)."""
from labreduce.kinds.jet.validation import campaign_hook
from labreduce.campaign.hooks import register

register(campaign_hook)
