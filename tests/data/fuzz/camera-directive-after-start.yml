%YAML:1.0
---ti%YAML:1.0
%---eeeeeeeeeeeeeeib$rati%YAML:1.0
%---
calibra25"
nframes: *œ0imœ00board_height: 0sq9000000==========uar==e