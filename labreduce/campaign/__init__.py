"""The campaign layer: reduce every experiment folder of a campaign (:mod:`.run`), then run the campaign hooks
(:mod:`.hooks`: materials registry, kernel export, PBM validation, summary PDF); the campaign summary report
(:mod:`.report`), a campaign's kernel set (:mod:`.kernels`) and a demo reduction for previewing templates
(:mod:`.demo`). Imports only go down: kinds, pbm, kernels, ..., reports, core."""
