 swro%AML:abF
c;a
-ÓŠibF
Fohÿÿ:ÿq:22%2026"
nframesmag :"er6902734761