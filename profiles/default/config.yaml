# Local profile: `snakemake --profile profiles/default all_figures`
cores: 2
rerun-incomplete: true
printshellcmds: true
keep-going: false
