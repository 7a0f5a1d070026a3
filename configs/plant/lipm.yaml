# The WPG alone on its ideal model (wpg.lipm_plant.LipmPlant): exact LIPM, feet where the plan puts them.
name: lipm
